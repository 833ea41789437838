"""A fixed reference workload for reading the step rates of the `steps`
bench on a shared machine: scipy's `eigsh` for the 100 lowest
Laplace-Beltrami eigenpairs of camel frame 0 (cotangent stiffness, lumped
mass, shift-invert at sigma = -0.01, as pyFM calls it), the figure the
functional-map issue quotes for this machine (0.50 s per frame). Run it
alternately with the bench: it tells how fast the shared machine is in
those minutes compared with when the issue's figures were taken.

    pip install numpy scipy
    python core/lab/benches/scipy_reference.py [OBJ] [REPEATS]

Prints the seconds of each eigsh call (the OBJ is read and the matrices
assembled once, untimed).
"""

import os
import sys
import time

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import eigsh

HERE = os.path.dirname(os.path.abspath(__file__))
OBJ = os.path.join(HERE, "..", "..", "..", "examples", "Mesh_models", "scene1", "model_0.obj")


def read_obj(path):
    v, f = [], []
    with open(path) as fh:
        for line in fh:
            if line.startswith("v "):
                v.append([float(x) for x in line.split()[1:4]])
            elif line.startswith("f "):
                f.append([int(t.split("/")[0]) - 1 for t in line.split()[1:4]])
    return np.asarray(v), np.asarray(f)


def laplacian(v, f):
    n = len(v)
    rows, cols, vals = [], [], []
    for k in range(3):
        i, j, o = f[:, k], f[:, (k + 1) % 3], f[:, (k + 2) % 3]
        a, b = v[i] - v[o], v[j] - v[o]
        cot = np.einsum("ij,ij->i", a, b) / np.linalg.norm(np.cross(a, b), axis=1)
        rows += [i, j]
        cols += [j, i]
        vals += [0.5 * cot, 0.5 * cot]
    w = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n))
    w = w - sp.diags(np.asarray(w.sum(axis=1)).ravel())
    area = 0.5 * np.linalg.norm(np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]), axis=1)
    mass = np.bincount(f.ravel(), weights=np.repeat(area / 3.0, 3), minlength=n)
    return -w, sp.diags(mass)


def main():
    path = sys.argv[1] if len(sys.argv) > 1 else OBJ
    repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 3
    v, f = read_obj(path)
    k, m = laplacian(v, f)
    for _ in range(repeats):
        t = time.perf_counter()
        vals, _ = eigsh(k.tocsc(), k=100, M=m.tocsc(), sigma=-0.01)
        print(f"eigsh k=100: {time.perf_counter() - t:.3f} s (lambda_1 {vals[1]:.6g})", flush=True)


if __name__ == "__main__":
    main()
