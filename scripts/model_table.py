#!/usr/bin/env python3
"""erosim's own model on the YADE harness's exports (`erosim import yade DIR`, then
`erosim run` into DIR/erosim_model/run) against YADE (DIR/eroded_mass.csv) and the
engine-compatible coupling (DIR/erosim_engine/free.csv): intact bonds at a few times and
M_e/M_0 at 1 s, per packing.

    scripts/model_table.py DIR [DIR ...]
"""
import csv, os, sys

TIMES = (0.1, 0.25, 0.5, 1.0)


def series(path, t, bonds, me, phase=None):
    out = []
    for r in csv.DictReader(open(path)):
        if phase and r.get('phase') != phase or r.get(t, '') == '':
            continue
        out.append((float(r[t]), int(float(r[bonds])), float(r[me])))
    return out


def at(s, t):
    return min(s, key=lambda x: abs(x[0] - t))


print('| run | ' + ' | '.join('bonds at %g s (YADE / engine-compatible / erosim model)' % t for t in TIMES) + ' | M_e/M_0 at 1 s (YADE / engine-compatible / erosim model) |')
print('|---|' + '---|' * (len(TIMES) + 1))
for d in sys.argv[1:]:
    d = d.rstrip('/')
    paths = [os.path.join(d, 'eroded_mass.csv'), os.path.join(d, 'erosim_engine', 'free.csv'),
             os.path.join(d, 'erosim_model', 'run', 'time_series.csv')]
    if not all(os.path.exists(p) for p in paths):
        continue
    y = series(paths[0], 'time_since_release_s', 'intact_bonds', 'Me_over_M0', 'free')
    e = series(paths[1], 'time_since_release_s', 'intact_bonds', 'me_over_m0')
    m = series(paths[2], 'time_s', 'bonds', 'eroded_fraction')
    cells = ['%d / %d / %d' % (at(y, t)[1], at(e, t)[1], at(m, t)[1]) for t in TIMES]
    print('| %s | %s | %.4f / %.4f / %.4f |' % (os.path.basename(d), ' | '.join(cells), at(y, 1.0)[2], at(e, 1.0)[2], at(m, 1.0)[2]))
