#!/usr/bin/env python3
"""The engine's rules switched off one at a time (`erosim yade free DIR --without RULE
--out DIR/erosim_without_RULE`) against all of them (DIR/erosim_engine), over the
packings of each case (DIR name less `_sN`): intact bonds at a few times and M_e/M_0 at
the end, mean over the packings.

    scripts/ablation_table.py DIR [DIR ...]
"""
import csv, os, re, sys
from collections import defaultdict

TIMES = (0.1, 0.25, 0.5, 1.0)
VARIANTS = ['erosim_engine'] + ['erosim_without_' + r for r in
                                ('absolute_pressure', 'shell_density', 'crowded_switch_off', 'two_step_mean')]


def summary(path):
    rows = list(csv.DictReader(open(path)))
    at = lambda t: min(rows, key=lambda r: abs(float(r['time_since_release_s']) - t))
    return [int(at(t)['intact_bonds']) for t in TIMES], float(rows[-1]['me_over_m0'])


cases = defaultdict(lambda: defaultdict(list))
for d in sys.argv[1:]:
    d = d.rstrip('/')
    if not os.path.isdir(d):
        continue
    case = re.sub(r'_s\d+$', '', os.path.basename(d))
    for v in VARIANTS:
        p = os.path.join(d, v, 'free.csv')
        if os.path.exists(p):
            cases[case][v].append(summary(p))
for case, variants in sorted(cases.items()):
    print('\n## %s\n' % case)
    print('| rules | packings | ' + ' | '.join('intact bonds at %g s' % t for t in TIMES) + ' | M_e/M_0 at the end |')
    print('|---|---|' + '---|' * (len(TIMES) + 1))
    for v in VARIANTS:
        runs = variants.get(v, [])
        if not runs:
            continue
        n = len(runs)
        bonds = [sum(r[0][k] for r in runs) / n for k in range(len(TIMES))]
        me = sum(r[1] for r in runs) / n
        name = 'all the engine\'s' if v == 'erosim_engine' else 'without ' + v[len('erosim_without_'):]
        print('| %s | %d | %s | %.4f |' % (name, n, ' | '.join('%.0f' % b for b in bonds), me))
