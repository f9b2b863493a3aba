#!/usr/bin/env python3
"""Vertex merging's race (issue 39): time to relMSE 0.01 of each estimator on one scene against
a Mitsuba reference, renders at 1, 2, 4 … 512 spp of 64x64 until the relMSE is below 0.006.

relMSE: mean over pixels and channels of (x - ref)^2 / (ref^2 + 0.01), with the reference
box-averaged to 64x64. The samples per pixel to 0.01 are interpolated log-log between the two
renders around it; the time to 0.01 is those samples at the time per sample of the longest
render (the steadiest on a busy machine), and also interpolated between the two renders' own
times. Needs numpy and mitsuba (to read the EXRs).

Usage: python3 scripts/vcm_race.py PATHWAVE SCENE.gltf REFERENCE.exr BACKEND vcm,bdpt,path
"""
import re
import subprocess
import sys

import mitsuba as mi
import numpy as np

mi.set_variant('scalar_rgb')
bin_, scene, ref, backend = sys.argv[1:5]
size = 64
r = np.array(mi.Bitmap(ref))[..., :3].astype(np.float64)
f = r.shape[0] // size
r = r.reshape(size, f, size, f, 3).mean(axis=(1, 3))
def relmse(a): return float(((a - r) ** 2 / (r ** 2 + 0.01)).mean())
for integ in sys.argv[5].split(','):
    pts = []
    for spp in [1, 2, 4, 8, 16, 32, 64, 128, 256, 512]:
        out = subprocess.run([bin_, 'render', scene, '--integrator', integ, '--backend', backend,
            '--width', str(size), '--height', str(size), '--spp', str(spp), '--seed', '1',
            '-o', '/tmp/vcm_race.exr'], capture_output=True, text=True)
        m = re.search(r': ([0-9.]+) s,', out.stdout + out.stderr)
        t = float(m.group(1))
        e = relmse(np.array(mi.Bitmap('/tmp/vcm_race.exr'))[..., :3].astype(np.float64))
        pts.append((spp, t, e))
        print(f"{integ} {backend} spp {spp}: {t:.2f} s relMSE {e:.4g}", flush=True)
        if e < 0.006 or t > 60: break
    # spp and time to 0.01, log-log between the points around it
    spp01 = tt = None
    for (s0, t0, e0), (s1, t1, e1) in zip(pts, pts[1:]):
        if e0 >= 0.01 > e1:
            a = (np.log(0.01) - np.log(e0)) / (np.log(e1) - np.log(e0))
            spp01 = float(np.exp(np.log(s0) + a * (np.log(s1) - np.log(s0))))
            tt = float(np.exp(np.log(t0) + a * (np.log(t1) - np.log(t0))))
    s_last, t_last, _ = pts[-1]
    steady = None if spp01 is None else spp01 * t_last / s_last
    print(f"== {integ} {backend}: relMSE 0.01 at {spp01} spp; {steady} s at {t_last / s_last:.4f} s "
          f"per spp ({tt} s between the two renders)", flush=True)
