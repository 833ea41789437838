"""The whole Functional_Map work of the camel scene with the Python stack
(pyFM, pip package `pyfmaps`, tested with 1.3.1), timed, for comparison with
`dynmesh run --config` (see fmap_accuracy.rs for the accuracy side).

    /work/venv-tools/bin/pip install pyfmaps
    /usr/bin/time -v /work/venv-tools/bin/python core/engine/benches/python_fmap.py [SCENE] [OUT]

The work: the 10 frames' Laplace-Beltrami spectra (k = 100, once per frame),
WKS descriptors (n_descr 100, subsample_step 4), then for each of the 9
consecutive pairs the fit (K = 20, fit_params of the spec, orientation term
w_orient = 1) and ZoomOut 20 -> 100 (20 iterations of step 4, the 'auto'
schedule of dynmesh), and the point-to-point map, saved like the pipeline
(FMC_T0000_T0001.npy, FMV_T0001_T0000.npy). Prints the wall time of each
phase and the total (the interpreter start and imports are included in the
/usr/bin/time figure only).
"""

import os
import re
import sys
import time

import numpy as np
from pyFM.functional import FunctionalMapping
from pyFM.mesh import TriMesh

HERE = os.path.dirname(os.path.abspath(__file__))
SCENE = os.path.join(HERE, "..", "..", "..", "examples", "Mesh_models", "scene1")


def natural_key(p):
    return [int(t) if t.isdigit() else t.lower() for t in re.split(r"(\d+)", p)]


def main():
    scene = sys.argv[1] if len(sys.argv) > 1 else SCENE
    out = sys.argv[2] if len(sys.argv) > 2 else None
    files = sorted((f for f in os.listdir(scene) if f.endswith(".obj")), key=natural_key)
    t_all = time.perf_counter()
    t = time.perf_counter()
    meshes = [TriMesh(os.path.join(scene, f)) for f in files]
    for m in meshes:
        m.process(k=100)
    t_spec = time.perf_counter() - t
    t_fit = t_zo = t_pre = 0.0
    for p in range(len(meshes) - 1):
        fm = FunctionalMapping(meshes[p], meshes[p + 1])
        t = time.perf_counter()
        fm.preprocess(n_descr=100, descr_type="WKS", subsample_step=4, k_process=100, k_descr=100)
        t_pre += time.perf_counter() - t
        t = time.perf_counter()
        fm.fit(K=(20, 20), w_descr=1e-1, w_lap=1e-3, w_dcomm=1, w_orient=1.0)
        t_fit += time.perf_counter() - t
        t = time.perf_counter()
        c = np.asarray(fm.zoomout_refine(FM=fm.FM_12, nit=20, step=4))
        p2p = fm.get_p2p(FM=c)
        t_zo += time.perf_counter() - t
        if out:
            d = os.path.join(out, "Transform_Matrices")
            os.makedirs(d, exist_ok=True)
            np.save(os.path.join(d, f"FMC_T{p:04d}_T{p + 1:04d}.npy"), c)
            np.save(os.path.join(d, f"FMV_T{p + 1:04d}_T{p:04d}.npy"), np.asarray(p2p, dtype=np.int64))
    total = time.perf_counter() - t_all
    print(f"{len(meshes)} frames, {len(meshes) - 1} pairs")
    print(f"spectra (k=100)          {t_spec:8.2f} s")
    print(f"descriptors (WKS)        {t_pre:8.2f} s")
    print(f"fit (K=20, orientation)  {t_fit:8.2f} s")
    print(f"ZoomOut 20->100 + p2p    {t_zo:8.2f} s")
    print(f"total                    {total:8.2f} s")


if __name__ == "__main__":
    main()
