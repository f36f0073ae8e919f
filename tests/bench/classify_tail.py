#!/usr/bin/python3
"""Classify's handler time as the server measures it, over a window of time (docs/server.md, I).

    /usr/bin/python3 tests/bench/classify_tail.py --metrics 127.0.0.1:9464 --seconds 8

Reads the server's /metrics twice, --seconds apart, and prints, for the calls handled in
between, the percentiles of `oldex_classify_seconds` (the handler's wall clock) and of
`oldex_classify_cpu_seconds` (the part of it the handler's thread ran; the rest it waited for a
core). A percentile is given as the histogram bucket it falls in ("<= 50 us"), and the shares
of calls at or under 25, 50 and 100 us exactly. With --metrics-auth on the server, pass a reader
or admin token with --token-file.
"""

import argparse
import base64
import sys
import time
import urllib.error
import urllib.request

HISTOGRAMS = ("oldex_classify_seconds", "oldex_classify_cpu_seconds")


def scrape(address, token):
    request = urllib.request.Request(f"http://{address}/metrics")
    if token:
        basic = base64.b64encode(f"oldex:{token}".encode()).decode()
        request.add_header("Authorization", f"Basic {basic}")
    try:
        with urllib.request.urlopen(request, timeout=10) as page:
            return page.read().decode()
    except (urllib.error.URLError, OSError) as e:
        sys.exit(f"classify_tail: cannot read http://{address}/metrics: {e}")


def buckets(page, name):
    """{upper bound: cumulative count} of histogram `name` on a Prometheus text page."""
    out = {}
    prefix = name + "_bucket{"
    for line in page.splitlines():
        if not line.startswith(prefix):
            continue
        labels, value = line[len(prefix):].rsplit("} ", 1)
        le = dict(item.split("=", 1) for item in labels.split(","))["le"].strip('"')
        out[float(le)] = float(value)
    if not out:
        sys.exit(f"classify_tail: no histogram {name} on the page (is this an oldex-server?)")
    return out


def describe(before, after):
    bounds = sorted(after)
    counts = [after[b] - before.get(b, 0.0) for b in bounds]
    total = counts[-1]
    if total <= 0:
        return "no calls in the window"

    def percentile(q):
        for b, c in zip(bounds, counts):
            if c >= q * total:
                return "<= %g us" % (b * 1e6) if b != float("inf") else "> %g us" % (bounds[-2] * 1e6)
        return "?"

    shares = ", ".join("%.2f %% <= %g us" % (100.0 * c / total, b * 1e6)
                       for b, c in zip(bounds, counts) if b in (25e-6, 50e-6, 100e-6))
    return "%d calls: p50 %s, p99 %s, p99.9 %s; %s" % (
        total, percentile(0.5), percentile(0.99), percentile(0.999), shares)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--metrics", required=True, help="HOST:PORT of --metrics-listen")
    parser.add_argument("--seconds", type=float, default=8.0, help="the window (default 8)")
    parser.add_argument("--token-file", help="a reader or admin token, with --metrics-auth")
    args = parser.parse_args()
    if args.seconds <= 0:
        parser.error("--seconds must be positive")
    token = open(args.token_file).read().strip() if args.token_file else ""
    first = scrape(args.metrics, token)
    time.sleep(args.seconds)
    last = scrape(args.metrics, token)
    for name in HISTOGRAMS:
        print("%s: %s" % (name, describe(buckets(first, name), buckets(last, name))))


if __name__ == "__main__":
    main()
