#!/usr/bin/env python3
"""Benchmark data shaped like the paper's joint-angle performances.

Nine behaviours, each a pair of sinusoids over 15 frames (theta2 and theta3, 30 numeric
attributes theta2_01 ... theta3_15).  The three curls share one motion and differ only by a dip
of 35 degrees in one theta3 frame (frames 4, 8 and 12), so they are hard to tell apart.  Every
instance carries Gaussian noise per angle (sigma 4 for theta2, 3 for theta3), and an offset that
grows with the repetition it falls in (20 repetitions over the file: 3.8 and 2.1 degrees each),
the accumulated error of the imitation game.

usage: gen_paperlike.py STEM N SEED

writes STEM.names and STEM.data (C4.5, N training instances), STEM.test (max(1000, N/10) test
instances), and the same two sets as STEM.csv and STEM_test.csv (a header, the label last).
The output depends only on N and SEED.
"""
import math
import random
import sys

BEHAVIOURS = ['wave', 'hail', 'cheer', 'exercise', 'flap', 'weights', 'curl_a', 'curl_b', 'curl_c']
CURL_DIP_FRAME = {'curl_a': 3, 'curl_b': 7, 'curl_c': 11}  # 0-based frame of theta3's dip
FRAMES = 15
REPETITIONS = 20
COLUMNS = (['theta2_%02d' % f for f in range(1, FRAMES + 1)] +
           ['theta3_%02d' % f for f in range(1, FRAMES + 1)])


def motion_parameters(rng):
    """Per behaviour: (base, amplitude, cycles, phase) for theta2, then the same for theta3."""
    return {b: (rng.uniform(20, 110), rng.uniform(15, 60), rng.choice([1, 2, 3]), rng.uniform(0, 6.28),
                rng.uniform(80, 140), rng.uniform(5, 40), rng.choice([1, 2]), rng.uniform(0, 6.28))
            for b in BEHAVIOURS}


def angles(params, frame_offset, rng):
    """One joint's 15 angles: a sinusoid, an offset and per-frame noise."""
    base, amplitude, cycles, phase, offset, sigma = params + frame_offset
    return [base + amplitude * math.sin(2 * math.pi * cycles * f / FRAMES + phase) + offset +
            rng.gauss(0, sigma) for f in range(FRAMES)]


def instance(rng, motions, index, count):
    """The index-th of count instances: its 30 angles (as text) and its behaviour."""
    repetition = REPETITIONS * index // count
    behaviour = BEHAVIOURS[rng.randrange(len(BEHAVIOURS))]
    motion = motions['curl_a'] if behaviour in CURL_DIP_FRAME else motions[behaviour]
    theta2 = angles(motion[:4], (repetition * 3.8, 4), rng)
    theta3 = angles(motion[4:], (repetition * 2.1, 3), rng)
    if behaviour in CURL_DIP_FRAME:
        theta3[CURL_DIP_FRAME[behaviour]] -= 35
    return ['%.2f' % v for v in theta2 + theta3], behaviour


def main(argv):
    if len(argv) != 4:
        sys.exit(__doc__)
    stem, count, seed = argv[1], int(argv[2]), int(argv[3])
    rng = random.Random(seed)
    motions = motion_parameters(rng)
    with open(stem + '.names', 'w') as names:
        names.write(', '.join(BEHAVIOURS) + '.\n\n')
        names.writelines('%s: continuous.\n' % c for c in COLUMNS)
    for c45, csv, n in ((stem + '.data', stem + '.csv', count),
                        (stem + '.test', stem + '_test.csv', max(1000, count // 10))):
        with open(c45, 'w') as c45_out, open(csv, 'w') as csv_out:
            csv_out.write(','.join(COLUMNS) + ',label\n')
            for i in range(n):
                values, behaviour = instance(rng, motions, i, n)
                line = ','.join(values) + ',' + behaviour + '\n'
                c45_out.write(line)
                csv_out.write(line)


if __name__ == '__main__':
    main(sys.argv)
