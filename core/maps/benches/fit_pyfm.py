"""Reference timings of the steps of `benches/fit.rs` with pyFM (pip package
`pyfmaps`, tested with 1.3.1), on the same camel pair.

    /work/venv-tools/bin/pip install pyfmaps
    /work/venv-tools/bin/python core/maps/benches/fit_pyfm.py

pyFM computes its own spectrum (k = 100) and WKS descriptors (n_descr 100,
subsample_step 4); the fit is pyFM's L-BFGS on the same energy (classic
Laplacian term, `use_resolvent_laplacian=False`), K = 20.
"""

import os
import time

import numpy as np
from pyFM.functional import FunctionalMapping
from pyFM.mesh import TriMesh

HERE = os.path.dirname(os.path.abspath(__file__))
SCENE = os.path.join(HERE, "..", "..", "..", "examples", "Mesh_models", "scene1")


def timed(label, f, runs=1):
    ts = []
    out = None
    for _ in range(runs):
        t = time.perf_counter()
        out = f()
        ts.append(time.perf_counter() - t)
    print(f"{label:40s} {1e3 * sorted(ts)[len(ts) // 2]:10.1f} ms")
    return out


def main():
    m1 = TriMesh(os.path.join(SCENE, "model_0.obj"))
    m2 = TriMesh(os.path.join(SCENE, "model_1.obj"))
    print(f"camel pair: {m1.n_vertices} / {m2.n_vertices} vertices")
    fm = FunctionalMapping(m1, m2)
    timed("preprocess (2 x eigs k=100 + WKS)", lambda: fm.preprocess(n_descr=100, descr_type="WKS", subsample_step=4, k_process=100))
    for w_orient in (0.0, 1.0):
        timed(
            f"fit K=20, w_orient={w_orient}",
            lambda: fm.fit(K=(20, 20), w_descr=1e-1, w_lap=1e-3, w_dcomm=1, w_orient=w_orient, use_resolvent_laplacian=False),
        )
    fm20 = fm.FM_12.copy()
    timed("p2p k=20", lambda: fm.get_p2p(FM=fm20), runs=3)
    fm100 = timed("ZoomOut 20->100 step 1", lambda: fm.zoomout_refine(FM=fm20, nit=80, step=1))
    timed("p2p k=100", lambda: fm.get_p2p(FM=np.asarray(fm100)), runs=3)
    timed("ICP K=20 (nit 10)", lambda: fm.icp_refine(FM=fm20, nit=10))


if __name__ == "__main__":
    main()
