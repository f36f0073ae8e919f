#!/usr/bin/python3
"""ITI on the benchmark streams, side by side with refitting and with scikit-learn, in one run.

For each stream it times, on this machine and in this run (docs/benchmarks.md explains why only
ratios are quoted):
  incremental   our tree brought up to date after every iteration (build/tests/bench/iti_versus,
                restructuring rebuild (the default), and adaptive / transpose where asked)
  our refit     our batch tree rebuilt from scratch after every iteration
  sk refit      scikit-learn's entropy tree refitted after every iteration
  sk once       one scikit-learn fit of the whole stream
Refits after every iteration are sampled on long streams (every K-th fit, times K), which the
table marks with '~'.  The trees of our modes are checked equal (iti_versus fails otherwise).

usage: iti_versus.py [--build DIR] [--streams agrawal,sea,...] [--adaptive] [--transpose]
"""
import argparse
import csv
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
from sklearn.tree import DecisionTreeClassifier

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

# name -> (oldexctl stream arguments, or None for the paper-like generator; examples)
STREAMS = {
    'agrawal': (['agrawal', '--functions', '1,3,5,1,3,5', '--per-concept', '1500'], 9000),
    'agrawal100k': (['agrawal', '--functions', '1,3,5,1,3,5', '--per-concept', '16667'], 100002),
    'sea': (['sea', '--per-concept', '2500'], 10000),
    'hyperplane': (['hyperplane'], 8000),
    'rbf': (['rbf'], 8000),
    'stagger': (['stagger', '--concepts', 'ABCABC', '--per-concept', '500'], 3000),
    'paper10k': (None, 10000),
}


def write_stream(name, build, directory, chunk):
    """Writes the stream as a CSV of attributes and class (no iteration or concept column)."""
    args, n = STREAMS[name]
    path = os.path.join(directory, name + '.csv')
    if args is None:
        stem = os.path.join(directory, name)
        subprocess.run([sys.executable, os.path.join(ROOT, 'tests/bench/gen_paperlike.py'), stem,
                        str(n), '1'], check=True, stdout=subprocess.DEVNULL)
        os.replace(stem + '.csv', path)
        return path
    raw = subprocess.run([os.path.join(build, 'clients/oldexctl/oldexctl'), 'stream'] + args +
                         ['--chunk', str(chunk)], check=True, capture_output=True, text=True).stdout
    rows = list(csv.reader(raw.splitlines()))
    with open(path, 'w', newline='') as f:
        csv.writer(f).writerows(row[2:] for row in rows)
    return path


def load(path):
    """Reads the CSV for scikit-learn: numbers as they are, symbols as ordinal codes."""
    with open(path) as f:
        rows = list(csv.reader(f))[1:]
    columns = list(zip(*rows))
    features = []
    for col in columns[:-1]:
        try:
            features.append([float(v) for v in col])
        except ValueError:
            codes = {s: i for i, s in enumerate(sorted(set(col)))}
            features.append([codes[v] for v in col])
    return np.array(features).T, np.array(columns[-1])


def sklearn_times(x, y, chunk, every):
    """(refit after every iteration, sampled every `every`; one fit of everything), seconds."""
    chunks = (len(y) + chunk - 1) // chunk
    refit = 0.0
    for c in range(chunks):
        last = c + 1 == chunks
        if (c + 1) % every != 0 and not last:
            continue
        n = min(len(y), (c + 1) * chunk)
        t0 = time.perf_counter()
        DecisionTreeClassifier(criterion='entropy', random_state=0).fit(x[:n], y[:n])
        s = time.perf_counter() - t0
        refit += s if last and (c + 1) % every != 0 else s * every
    t0 = time.perf_counter()
    DecisionTreeClassifier(criterion='entropy', random_state=0).fit(x, y)
    return refit, time.perf_counter() - t0


def seconds(s):
    return '%.3g s' % s


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--build', default=os.path.join(ROOT, 'build'), help='build directory')
    parser.add_argument('--streams', default='agrawal,sea,hyperplane,rbf,stagger,paper10k',
                        help='comma-separated: ' + ', '.join(STREAMS))
    parser.add_argument('--transpose', action='store_true',
                        help='also time ITI 3.10-style transposition (slow on noisy streams)')
    parser.add_argument('--adaptive', action='store_true',
                        help='also time adaptive (transposition on a budget of one rebuild)')
    parser.add_argument('--chunk', type=int, default=100, help='examples per iteration')
    parser.add_argument('--max-fits', type=int, default=100,
                        help='sample refits so that at most this many are timed per stream')
    a = parser.parse_args()
    versus = os.path.join(a.build, 'tests/bench/iti_versus')
    for tool in (versus, os.path.join(a.build, 'clients/oldexctl/oldexctl')):
        if not os.path.exists(tool):
            sys.exit('iti_versus.py: %s not found: build first (or give --build)' % tool)
    names = a.streams.split(',')
    for name in names:
        if name not in STREAMS:
            sys.exit('iti_versus.py: unknown stream %r (known: %s)' % (name, ', '.join(STREAMS)))
    modes = ['rebuild'] + (['adaptive'] if a.adaptive else []) + \
        (['transpose'] if a.transpose else []) + ['refit']
    print('| stream | examples | tests | incremental | our refit | sk refit | sk once | '
          'incr / sk refit | incr / our refit | incr / sk once |')
    print('|---|---|---|---|---|---|---|---|---|---|')
    with tempfile.TemporaryDirectory() as directory:
        for name in names:
            print('iti_versus.py: %s ...' % name, file=sys.stderr, flush=True)
            path = write_stream(name, a.build, directory, a.chunk)
            x, y = load(path)
            chunks = (len(y) + a.chunk - 1) // a.chunk
            every = max(1, (chunks + a.max_fits - 1) // a.max_fits)
            run = subprocess.run([versus, path, '--chunk', str(a.chunk), '--modes', ','.join(modes),
                                  '--refit-every', str(every)], capture_output=True, text=True)
            if run.returncode != 0:
                sys.exit('iti_versus.py: %s: %s' % (name, run.stderr.strip()))
            ours = {r['mode']: r for r in map(json.loads, run.stdout.splitlines())}
            sk_refit, sk_once = sklearn_times(x, y, a.chunk, every)
            inc = ours['rebuild']['seconds']
            mark = '~' if every > 1 else ''
            extra = ''.join(' (%s %s)' % (m, seconds(ours[m]['seconds']))
                            for m in ('adaptive', 'transpose') if m in ours)
            print('| %s | %d | %d | %s%s | %s%s | %s%s | %s | %.3f | %.2f | %.1f |' %
                  (name, len(y), ours['rebuild']['tests'], seconds(inc), extra, mark,
                   seconds(ours['refit']['seconds']), mark, seconds(sk_refit), seconds(sk_once),
                   inc / sk_refit, inc / ours['refit']['seconds'], inc / sk_once), flush=True)


if __name__ == '__main__':
    main()
