"""Generates the remeshed camel frame of the `fmap_accuracy` bench (case c).

A different triangulation of the same surface with a known correspondence:
frame 0 of the bundled camel (`examples/Mesh_models/scene1/model_0.obj`) is
midpoint-subdivided (same surface, 4x the faces) and then decimated by
quadric edge collapse (`fast-simplification`) to about 3,500 vertices, so that
the vertices and the connectivity are unrelated to the original ones. The
truth of every new vertex is its closest point on the ORIGINAL surface, as a
triangle of model_0 and barycentric coordinates.

Outputs (under core/engine/benches/data/):
  camel0_remeshed.obj       the new mesh (5 decimals)
  camel0_remeshed_truth.txt one line per new vertex: `face b0 b1 b2`
                            (face: 0-based triangle of model_0.obj as read
                            by dynmesh, i.e. the file's f-lines in order)

Run: /work/venv-tools/bin/python core/engine/benches/make_remesh.py
(needs numpy, trimesh, fast-simplification).
"""

from pathlib import Path

import fast_simplification
import numpy as np
import trimesh

ROOT = Path(__file__).resolve().parents[3]
SRC = ROOT / "examples/Mesh_models/scene1/model_0.obj"
OUT = Path(__file__).resolve().parent / "data"
TARGET_VERTICES = 3500


def read_obj(path):
    """v / f lines only, like dynmesh's reader (no welding)."""
    v, f = [], []
    for line in path.read_text().splitlines():
        p = line.split()
        if not p:
            continue
        if p[0] == "v":
            v.append([float(x) for x in p[1:4]])
        elif p[0] == "f":
            idx = [int(t.split("/")[0]) for t in p[1:]]
            idx = [i - 1 if i > 0 else len(v) + i for i in idx]
            for k in range(1, len(idx) - 1):
                f.append([idx[0], idx[k], idx[k + 1]])
    return np.array(v), np.array(f, dtype=np.int64)


def closest_points(mesh, pts, k=24):
    """Closest point on `mesh` of every point: exact over the k faces with
    the nearest centroids (k is ample for a mesh ~4x coarser than the query
    spacing); no rtree needed."""
    from scipy.spatial import cKDTree

    tris = mesh.triangles
    _, cand = cKDTree(tris.mean(axis=1)).query(pts, k=k)
    q = np.repeat(pts, k, axis=0)
    c = trimesh.triangles.closest_point(tris[cand.ravel()], q)
    d = np.linalg.norm(c - q, axis=1).reshape(len(pts), k)
    best = d.argmin(axis=1)
    rows = np.arange(len(pts))
    tri = cand[rows, best]
    closest = c.reshape(len(pts), k, 3)[rows, best]
    return closest, d[rows, best], tri


def main():
    v, f = read_obj(SRC)
    orig = trimesh.Trimesh(v, f, process=False)
    sv, sf = trimesh.remesh.subdivide(v, f)
    # Decimate the 4x mesh to the target count (quadric collapse moves the
    # vertices slightly off the surface; the truth is the closest point).
    ratio = 1.0 - TARGET_VERTICES / len(sv)
    nv, nf = fast_simplification.simplify(sv, sf, target_reduction=ratio, agg=5)
    nv = np.round(nv, 5)
    new = trimesh.Trimesh(nv, nf, process=False)
    # Keep only referenced vertices (simplify already compacts; be safe).
    used = np.unique(nf)
    assert len(used) == len(nv), "unreferenced vertices"
    closest, dist, tri = closest_points(orig, nv)
    bary = trimesh.triangles.points_to_barycentric(orig.triangles[tri], closest)
    bary = np.clip(bary, 0.0, 1.0)
    bary /= bary.sum(axis=1, keepdims=True)
    OUT.mkdir(exist_ok=True)
    with open(OUT / "camel0_remeshed.obj", "w") as fh:
        fh.write("# camel frame 0, midpoint-subdivided then quadric-decimated (make_remesh.py)\n")
        for p in nv:
            fh.write("v %.5f %.5f %.5f\n" % tuple(p))
        for t in nf:
            fh.write("f %d %d %d\n" % (t[0] + 1, t[1] + 1, t[2] + 1))
    with open(OUT / "camel0_remeshed_truth.txt", "w") as fh:
        fh.write("# face b0 b1 b2: closest point on model_0.obj of each vertex of camel0_remeshed.obj\n")
        for t, b in zip(tri, bary):
            fh.write("%d %.4f %.4f %.4f\n" % (t, b[0], b[1], b[2]))
    print(
        f"{len(nv)} vertices, {len(nf)} faces; distance to the original surface: "
        f"mean {dist.mean():.2e}, max {dist.max():.2e} (sqrt(area) {np.sqrt(orig.area):.3f}); "
        f"watertight {new.is_watertight}, normals consistent {new.is_winding_consistent}"
    )


if __name__ == "__main__":
    main()
