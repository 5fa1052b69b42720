#!/usr/bin/env python3
"""Side-by-side table of free runs: YADE-LBM (the harness's eroded_mass.csv) against
erosim's engine-compatible coupling (erosim_engine/free.csv, from `erosim yade free DIR`)
on the same exports. Run folders are grouped by case (their name less the `_sN` seed);
for each case: intact bonds and M_e/M_0 at a few times, per seed, and whether erosim's
intact-bond curve of each seed lies within the band of the YADE packings (min-max over
seeds) over the first 0.5 s.

    scripts/yade_table.py DIR [DIR ...]
"""
import csv, os, re, sys
from collections import defaultdict

TIMES = (0.1, 0.25, 0.5, 1.0)


def read(path, lb, bonds, me, t):
    rows = {}
    with open(path) as f:
        for r in csv.DictReader(f):
            if r.get('phase', 'free') != 'free' or r.get(t, '') == '':
                continue
            rows[int(r[lb])] = (float(r[t]), int(r[bonds]), float(r[me]))
    return rows


def at(rows, time):
    best = min(rows.items(), key=lambda kv: abs(kv[1][0] - time))
    return best[1]


cases = defaultdict(list)
for d in sys.argv[1:]:
    d = d.rstrip('/')
    if not os.path.isdir(d):
        continue
    y, e = os.path.join(d, 'eroded_mass.csv'), os.path.join(d, 'erosim_engine', 'free.csv')
    if not (os.path.exists(y) and os.path.exists(e)):
        print('skipped (no eroded_mass.csv or erosim_engine/free.csv):', d)
        continue
    yade = read(y, 'lb_step', 'intact_bonds', 'Me_over_M0', 'time_since_release_s')
    ero = read(e, 'lb_step', 'intact_bonds', 'me_over_m0', 'time_since_release_s')
    cases[re.sub(r'_s\d+$', '', os.path.basename(d))].append((os.path.basename(d), yade, ero))

for case, runs in sorted(cases.items()):
    print('\n## %s (%d packings)\n' % (case, len(runs)))
    print('| run | ' + ' | '.join('bonds at %g s (YADE / erosim)' % t for t in TIMES) + ' | M_e/M_0 at 1 s (YADE / erosim) |')
    print('|---|' + '---|' * (len(TIMES) + 1))
    for name, yade, ero in runs:
        cells = ['%d / %d' % (at(yade, t)[1], at(ero, t)[1]) for t in TIMES]
        print('| %s | %s | %.4f / %.4f |' % (name, ' | '.join(cells), at(yade, 1.0)[2], at(ero, 1.0)[2]))
    # The YADE band over the packings at each common sample up to 0.5 s.
    steps = sorted(set.intersection(*[set(y) for _, y, _ in runs]))
    steps = [s for s in steps if runs[0][1][s][0] <= 0.5 + 1e-9]
    inside = []
    for name, _, ero in runs:
        n = ok = 0
        for s in steps:
            if s not in ero:
                continue
            lo = min(y[s][1] for _, y, _ in runs)
            hi = max(y[s][1] for _, y, _ in runs)
            n += 1
            ok += lo <= ero[s][1] <= hi
        inside.append('%s %d/%d' % (name, ok, n))
    print('\nerosim inside the YADE band (min-max over the %d packings) up to 0.5 s: %s' % (len(runs), ', '.join(inside)))
