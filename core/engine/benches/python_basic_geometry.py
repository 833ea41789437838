"""The Global Geometry table computed with the Python stack the spec's toolbox
uses (trimesh, numpy, scipy, pandas, matplotlib), for whole-process timing
against `dynmesh run`. It measures the same quantities the same way (no
welding: process=False) and writes a CSV and a summary plot.

    python core/engine/benches/python_basic_geometry.py examples/Mesh_models/scene1 /tmp/py-results
"""

import re
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import scipy.sparse as sp
import trimesh


def natural_key(p):
    return [int(t) if t.isdigit() else t.lower() for t in re.split(r"(\d+)", p.name)]


def cotan_laplacian(v, f):
    rows, cols, vals = [], [], []
    for k in range(3):
        i, j, o = f[:, (k + 1) % 3], f[:, (k + 2) % 3], f[:, k]
        a, b = v[i] - v[o], v[j] - v[o]
        cot = np.einsum("ij,ij->i", a, b) / np.maximum(np.linalg.norm(np.cross(a, b), axis=1), 1e-300)
        rows += [i, j]
        cols += [j, i]
        vals += [cot / 2, cot / 2]
    n = len(v)
    w = sp.coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n)).tocsr()
    return w - sp.diags(np.asarray(w.sum(axis=1)).ravel())


def load_obj(path):
    """The file's own vertices and faces (trimesh's OBJ loader splits vertices
    by normal index, which changes the connectivity)."""
    vs, fs = [], []
    for line in path.read_text().splitlines():
        if line.startswith("v "):
            vs.append(line.split()[1:4])
        elif line.startswith("f "):
            idx = [int(t.split("/")[0]) for t in line.split()[1:]]
            fs += [[idx[0], idx[k], idx[k + 1]] for k in range(1, len(idx) - 1)]
    v = np.array(vs, dtype=float)
    f = np.array(fs, dtype=np.int64)
    f = np.where(f < 0, f + len(v), f - 1)
    return trimesh.Trimesh(v, f, process=False)


def measure(path, prev_cm):
    m = load_obj(path)
    v, f = m.vertices, m.faces
    area = m.area
    volume = m.volume
    watertight = m.is_watertight and m.is_winding_consistent
    w = cotan_laplacian(v, f)
    va = np.bincount(f.ravel(), weights=np.repeat(m.area_faces / 3, 3), minlength=len(v))
    K = m.vertex_defects / np.maximum(va, 1e-300)
    Hn = -(w @ v) / np.maximum(va, 1e-300)[:, None]
    H = np.einsum("ij,ij->i", Hn, m.vertex_normals) / 2
    hull = m.convex_hull.volume
    cm = m.center_mass if watertight else m.triangles_center.T @ m.area_faces / area
    bbox = m.extents
    c = (m.triangles_center * m.area_faces[:, None]).sum(0) / area
    d = m.triangles_center - c
    cov = (d * m.area_faces[:, None]).T @ d / area
    lam = np.sort(np.linalg.eigvalsh(cov))[::-1]
    chi = m.euler_number
    comps = len(m.split(only_watertight=False))
    return {
        "frame": path.name,
        "n_vertices": len(v),
        "n_faces": len(f),
        "area": area,
        "volume": volume,
        "is_watertight": watertight,
        "sphericity": np.pi ** (1 / 3) * (6 * abs(volume)) ** (2 / 3) / area,
        "convexity": volume / hull,
        "cm_x": cm[0],
        "cm_y": cm[1],
        "cm_z": cm[2],
        "cm_displacement": 0.0 if prev_cm is None else float(np.linalg.norm(cm - prev_cm)),
        "mean_gaussian_curvature": (K * va).sum() / area,
        "mean_abs_gaussian_curvature": (abs(K) * va).sum() / area,
        "total_abs_gaussian_curvature": (abs(K) * va).sum(),
        "gaussian_curvature_std": np.sqrt(np.average((K - np.average(K, weights=va)) ** 2, weights=va)),
        "mean_mean_curvature": (H * va).sum() / area,
        "mean_abs_mean_curvature": (abs(H) * va).sum() / area,
        "willmore_energy": (H**2 * va).sum(),
        "euler_number": chi,
        "genus": (2 * comps - chi) / 2 if watertight else np.nan,
        "n_boundary_edges": int((np.bincount(m.edges_unique_inverse) == 1).sum()),
        "n_components": comps,
        "bbox_dx": bbox[0],
        "bbox_dy": bbox[1],
        "bbox_dz": bbox[2],
        "bbox_diagonal": float(np.linalg.norm(bbox)),
        "elongation": np.sqrt(lam[0] / lam[1]),
        "flatness": np.sqrt(lam[1] / lam[2]),
        "surface_to_volume": area / volume,
        "radius_of_gyration": np.sqrt(lam.sum()),
    }, cm


def main():
    scene, out = Path(sys.argv[1]), Path(sys.argv[2])
    rows, prev = [], None
    for p in sorted(scene.glob("*.obj"), key=natural_key):
        row, prev = measure(p, prev)
        rows.append(row)
    df = pd.DataFrame(rows)
    out.mkdir(parents=True, exist_ok=True)
    df.to_csv(out / "features_computed.csv", index=False)
    cols = [c for c in df.columns if c != "frame"]
    fig, axes = plt.subplots(6, 5, figsize=(25, 25))
    for ax, c in zip(axes.ravel(), cols):
        ax.plot(df.index, df[c], marker="o")
        ax.set_title(c)
    fig.savefig(out / "mesh_evolution_summary.png")


if __name__ == "__main__":
    main()
