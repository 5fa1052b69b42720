#!/usr/bin/env python3
"""Fig 8 at paper scale from `erosim yade free` runs (free.csv of each DIR): N_cφ/N_c and
intact bonds at 1 s, M_e/M_0, the Reynolds numbers Q/ν and u_max·d_h/ν at the end, per run,
then per case (DIR name less `_sN`) the mean and range over the packings.

    scripts/paper_table.py DIR [DIR ...]
"""
import csv, os, re, sys
from collections import defaultdict

cases = defaultdict(list)
for d in sys.argv[1:]:
    p = os.path.join(d.rstrip('/'), 'erosim_engine', 'free.csv')
    if not os.path.exists(p):
        continue
    rows = list(csv.DictReader(open(p)))
    first, last = rows[0], rows[-1]
    at1 = min(rows, key=lambda r: abs(float(r['time_since_release_s']) - 1.0))
    ratio = float(at1['frictional_contacts']) / max(1.0, float(at1['contacts']))
    b0 = int(first['intact_bonds'])
    cases[re.sub(r'_s\d+$', '', os.path.basename(d.rstrip('/')))].append(dict(
        run=os.path.basename(d.rstrip('/')), ratio=ratio, bonds=int(at1['intact_bonds']), me=float(last['me_over_m0']),
        req=float(last['reynolds_q']), reu=float(last['reynolds_umax_dh']), t=float(at1['time_since_release_s'])))

print('| case | packings | N_cφ/N_c at 1 s: mean [min, max] | intact bonds at 1 s | M_e/M_0 at 1 s | Q/ν at 1 s | u_max d_h/ν at 1 s |')
print('|---|---|---|---|---|---|---|')
for case, runs in sorted(cases.items()):
    r = [x['ratio'] for x in runs]
    f = lambda k, fmt: ', '.join(fmt % x[k] for x in runs)
    print('| %s | %d | %.3f [%.3f, %.3f] | %s | %s | %s | %s |' % (case, len(runs), sum(r) / len(r), min(r), max(r),
          f('bonds', '%d'), f('me', '%.4f'), f('req', '%.2f'), f('reu', '%.1f')))
