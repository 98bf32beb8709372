"""The envelope surface: stopping points -> a closed mesh, its extents and its sections.

Turns the incisor stopping points of an envelope run into a closed, watertight
triangle mesh (convex hull or non-convex 3-D alpha shape), derives its volume,
area and extents, and cuts it into the outlines and sections that Posselt's
figures draw (:mod:`envelope.outputs.projection_figures` draws them).

Frame and units
---------------
All inputs and outputs are in millimetres in the skull frame:
``x`` anterior, ``y`` left, ``z`` superior. Points are displacements of the
lower incisor from its rest position, so rest is the origin. Opening therefore
shows up as negative ``z``, protrusion as positive ``x`` and a movement to the
subject's left as positive ``y``. Metrics convert volume to cm^3 and area to
cm^2; all lengths stay in mm.
"""

from __future__ import annotations

import math
from enum import Enum

import numpy as np
import trimesh
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import ConvexHull, Delaunay, QhullError

from ..frame import PLANES

__all__ = [
    "HullMethod",
    "envelope_mesh",
    "metrics",
    "midsagittal_section",
    "projection_outline",
    "projection_outlines",
]

#: Growth factor applied to alpha when the alpha shape is not a valid closed
#: manifold (e.g. pinched edges/vertices); repeated until the convex hull.
ALPHA_GROWTH = 1.25

#: Points are rounded to this grid (mm) before meshing: far below the settle rule's 0.1 mm, and
#: it merges the hundreds of movements that end in the intercuspal position, whose 1e-6 mm
#: scatter would otherwise give slivers that no alpha radius closes into a manifold (above
#: about 1000 stopping points the alpha shape then fell back to the convex hull).
MERGE_MM = 0.01

#: Default alpha radius (mm) of the envelope mesh: at 8 mm (about the spacing of 400 stopping
#: points) the shape lost up to a quarter of the volume between refinement rounds (a thin slab
#: along the teeth fell out of it); from 10 mm up it is stable, and 12 mm changes the volume of
#: 400 to 3200 uniform directions by under 0.5 % against 10 mm (docs/validation.md).
DEFAULT_ALPHA_MM = 12.0

#: Default 2-D alpha (mm) for :func:`projection_outline`.
OUTLINE_ALPHA_MM = 8.0


# Face k of a tetrahedron is the one opposite vertex k (scipy convention for
# ``Delaunay.neighbors``).
_TET_FACES = np.array([[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]])
_TRI_EDGES = np.array([[1, 2], [0, 2], [0, 1]])


class HullMethod(str, Enum):
    """How the closed envelope surface is built from the stopping points."""

    CONVEX = "convex"
    ALPHA = "alpha"


# ---------------------------------------------------------------------------
# input checks
# ---------------------------------------------------------------------------


def _clean_points(points_mm: np.ndarray, dim: int) -> np.ndarray:
    """Return finite, unique points, rounded to :data:`MERGE_MM`, as a float (n, dim) array or
    raise ValueError."""
    pts = np.asarray(points_mm, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != dim:
        raise ValueError(f"expected an (n, {dim}) array of points, got shape {pts.shape}")
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    pts = np.unique(np.round(pts / MERGE_MM) * MERGE_MM, axis=0)
    need = dim + 1
    if len(pts) < need:
        raise ValueError(
            f"need at least {need} distinct finite points to build a {dim}-D hull, "
            f"got {len(pts)}"
        )
    centred = pts - pts.mean(axis=0)
    sv = np.linalg.svd(centred, compute_uv=False)
    if sv[0] == 0.0 or sv[dim - 1] <= 1e-9 * sv[0]:
        kind = "coplanar" if dim == 3 else "collinear"
        raise ValueError(
            f"points are (nearly) {kind}: need at least {need} points spanning "
            f"{dim} dimensions"
        )
    return pts


# ---------------------------------------------------------------------------
# simplicial-complex helpers (shared by the 3-D and 2-D alpha shapes)
# ---------------------------------------------------------------------------


def _circumradii(pts: np.ndarray, simplices: np.ndarray) -> np.ndarray:
    """Circumradius (mm) of each triangle (2-D) or tetrahedron (3-D); inf if degenerate."""
    p0 = pts[simplices[:, 0]]
    rel = pts[simplices[:, 1:]] - p0[:, None, :]  # (m, d, d)
    rhs = 0.5 * np.einsum("mij,mij->mi", rel, rel)
    det = np.linalg.det(rel)
    scale = np.max(np.abs(rel), axis=(1, 2)) ** rel.shape[1]
    ok = np.abs(det) > 1e-12 * np.maximum(scale, 1e-300)
    radii = np.full(len(simplices), np.inf)
    if np.any(ok):
        centre = np.linalg.solve(rel[ok], rhs[ok][..., None])[..., 0]
        radii[ok] = np.linalg.norm(centre, axis=1)
    return radii


def _components(neighbors: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Label simplices in ``mask`` by face-connected component (-1 outside mask)."""
    n = len(neighbors)
    src = np.repeat(np.arange(n), neighbors.shape[1])
    dst = neighbors.ravel()
    valid = (dst >= 0) & mask[src] & mask[np.clip(dst, 0, None)]
    graph = coo_matrix(
        (np.ones(int(valid.sum())), (src[valid], dst[valid])), shape=(n, n)
    )
    _, labels = connected_components(graph, directed=False)
    labels = labels.astype(int)
    labels[~mask] = -1
    return labels


def _solid_subset(
    neighbors: np.ndarray, radii: np.ndarray, alpha: float, sizes: np.ndarray
) -> np.ndarray:
    """Simplices kept for a given alpha: radius filter, cavity fill, largest component.

    Enclosed cavities (rejected simplices not face-connected to the outside of
    the Delaunay complex through other rejected simplices) are filled, since an
    envelope of motion is a solid region. Of the result, only the face-connected
    component with the largest total size (volume/area) is kept.
    """
    keep = radii <= alpha
    if not np.any(keep):
        return keep
    # exterior: rejected simplices reachable from the complex boundary
    rejected = ~keep
    labels = _components(neighbors, rejected)
    on_hull = np.any(neighbors < 0, axis=1) & rejected
    outside = np.isin(labels, np.unique(labels[on_hull])) & rejected
    keep = ~outside
    labels = _components(neighbors, keep)
    totals = np.bincount(labels[keep], weights=sizes[keep])
    return labels == int(np.argmax(totals))


def _boundary_facets(
    simplices: np.ndarray, neighbors: np.ndarray, keep: np.ndarray, local: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Facets of kept simplices whose neighbour is missing or not kept.

    Returns (facet vertex indices, index of owning simplex, local index of the
    opposite vertex).
    """
    nb = neighbors[keep]
    nb_kept = np.where(nb >= 0, keep[np.clip(nb, 0, None)], False)
    owner_local, which = np.nonzero(~nb_kept)
    owner = np.nonzero(keep)[0][owner_local]
    facets = simplices[owner[:, None], local[which]]
    return facets, owner, which


# ---------------------------------------------------------------------------
# 3-D envelope
# ---------------------------------------------------------------------------


def _vertex_manifold(faces: np.ndarray) -> bool:
    """True if the link of every vertex of a closed triangle mesh is one cycle."""
    nv = int(faces.max()) + 1
    # node (v, w): vertex w in the link of v; face (a, b, c) links (a,b)-(a,c) etc.
    a, b, c = faces[:, 0], faces[:, 1], faces[:, 2]
    centre = np.concatenate([a, b, c])
    u = np.concatenate([b, a, a])
    w = np.concatenate([c, c, b])
    key_u = centre.astype(np.int64) * nv + u
    key_w = centre.astype(np.int64) * nv + w
    keys, inv = np.unique(np.concatenate([key_u, key_w]), return_inverse=True)
    m = len(centre)
    graph = coo_matrix((np.ones(m), (inv[:m], inv[m:])), shape=(len(keys), len(keys)))
    n_comp, _ = connected_components(graph, directed=False)
    # link edges only join nodes of the same centre vertex, so every component
    # belongs to one vertex: manifold iff there is one component per vertex
    return n_comp == len(np.unique(keys // nv))


def _valid_closed(mesh: trimesh.Trimesh) -> bool:
    """Single closed, edge- and vertex-manifold, consistently wound, positive volume."""
    if len(mesh.faces) < 4:
        return False
    if not (mesh.is_watertight and mesh.is_winding_consistent):
        return False
    bodies = trimesh.graph.connected_components(
        mesh.face_adjacency, nodes=np.arange(len(mesh.faces))
    )
    if len(bodies) != 1:
        return False
    if not _vertex_manifold(mesh.faces):
        return False
    return bool(mesh.volume > 0)


def _alpha_mesh(pts: np.ndarray, tri: Delaunay, keep: np.ndarray) -> trimesh.Trimesh:
    """Outward-oriented boundary surface of the kept tetrahedra."""
    faces, owner, which = _boundary_facets(tri.simplices, tri.neighbors, keep, _TET_FACES)
    opposite = pts[tri.simplices[owner, which]]
    v0, v1, v2 = pts[faces[:, 0]], pts[faces[:, 1]], pts[faces[:, 2]]
    normal = np.cross(v1 - v0, v2 - v0)
    inward = np.einsum("ij,ij->i", normal, opposite - v0) > 0
    faces[inward] = faces[inward][:, [0, 2, 1]]
    mesh = trimesh.Trimesh(vertices=pts, faces=faces, process=False)
    mesh.remove_unreferenced_vertices()
    return mesh


def _convex_mesh(pts: np.ndarray) -> trimesh.Trimesh:
    mesh = trimesh.convex.convex_hull(pts)
    mesh.fix_normals()
    return mesh


def _delaunay(pts: np.ndarray) -> tuple[Delaunay, np.ndarray, float, np.ndarray]:
    """Delaunay simplices of 2-D or 3-D points with their circumradii [mm], the largest finite
    circumradius, and their measures (areas [mm^2] or volumes [mm^3])."""
    try:
        tri = Delaunay(pts)
    except QhullError as exc:  # pragma: no cover - degenerate input is rejected earlier
        raise ValueError(f"Delaunay triangulation failed: {exc}") from exc
    radii = _circumradii(pts, tri.simplices)
    finite = radii[np.isfinite(radii)]
    r_max = float(finite.max()) if len(finite) else 0.0
    rel = pts[tri.simplices[:, 1:]] - pts[tri.simplices[:, :1]]
    measures = np.abs(np.linalg.det(rel)) / math.factorial(pts.shape[1])
    return tri, radii, r_max, measures


def envelope_mesh(
    points_mm: np.ndarray,
    method: HullMethod,
    alpha_mm: float = DEFAULT_ALPHA_MM,
    min_coverage: float = 0.95,
) -> trimesh.Trimesh:
    """Closed envelope surface (mm) enclosing the stopping points.

    Parameters
    ----------
    points_mm:
        (n, 3) incisor displacements from rest, mm, skull frame.
    method:
        ``HullMethod.CONVEX`` for the convex hull, ``HullMethod.ALPHA`` for a
        non-convex alpha shape.
    alpha_mm:
        Alpha-shape radius in mm: Delaunay tetrahedra with circumradius
        <= ``alpha_mm`` are kept (ignored for the convex hull).
    min_coverage:
        Minimum fraction (0-1) of the distinct input points that must be
        vertices of the kept tetrahedra; guards against a tiny "largest
        component" that discards most stopping points (alpha shape only).

    Alpha shape robustness: enclosed cavities are filled (the envelope is a
    solid), only the largest face-connected set of tetrahedra is kept, and if
    the boundary is not a single closed, edge- and vertex-manifold,
    consistently wound surface of positive volume, or it covers fewer than
    ``min_coverage`` of the points, alpha is increased by 25% per step until
    every tetrahedron is kept; as a last resort the convex hull is returned.

    Returns
    -------
    trimesh.Trimesh
        Watertight, outward-wound mesh (vertices in mm). ``metadata`` holds
        ``"method"`` (str), ``"alpha_mm"`` (alpha actually used, mm; ``None``
        for the convex hull), ``"alpha_requested_mm"``, ``"convex_fallback"``
        (bool) and, for alpha shapes, ``"point_coverage"`` (fraction of points
        that are vertices of the kept tetrahedra).

    Raises
    ------
    ValueError
        Fewer than 4 distinct points, or all points (nearly) coplanar.
    """
    method = HullMethod(method)
    pts = _clean_points(points_mm, 3)

    if method is HullMethod.CONVEX:
        mesh = _convex_mesh(pts)
        mesh.metadata.update(
            method=method.value, alpha_mm=None, alpha_requested_mm=None, convex_fallback=False
        )
        return mesh

    if not (np.isfinite(alpha_mm) and alpha_mm > 0):
        raise ValueError(f"alpha_mm must be a positive finite number, got {alpha_mm}")
    if not 0.0 <= min_coverage <= 1.0:
        raise ValueError(f"min_coverage must be in [0, 1], got {min_coverage}")
    tri, radii, r_max, volumes = _delaunay(pts)

    alpha = float(alpha_mm)
    while True:
        keep = _solid_subset(tri.neighbors, radii, alpha, volumes)
        coverage = len(np.unique(tri.simplices[keep])) / len(pts)
        if np.any(keep) and coverage >= min_coverage:
            mesh = _alpha_mesh(pts, tri, keep)
            if _valid_closed(mesh):
                mesh.metadata.update(
                    method=method.value,
                    alpha_mm=alpha,
                    alpha_requested_mm=float(alpha_mm),
                    convex_fallback=False,
                    point_coverage=coverage,
                )
                return mesh
        if alpha >= r_max:
            break
        alpha *= ALPHA_GROWTH

    mesh = _convex_mesh(pts)
    mesh.metadata.update(
        method=method.value,
        alpha_mm=alpha,
        alpha_requested_mm=float(alpha_mm),
        convex_fallback=True,
        point_coverage=1.0,
    )
    return mesh


# ---------------------------------------------------------------------------
# metrics
# ---------------------------------------------------------------------------


def metrics(mesh: trimesh.Trimesh) -> dict[str, float]:
    """Clinical extents of an envelope mesh (vertices in mm, rest at origin).

    Keys:

    - ``volume_cm3``: enclosed volume, cm^3 (mm^3 / 1000).
    - ``area_cm2``: surface area, cm^2 (mm^2 / 100).
    - ``max_opening_mm``: vertical opening, ``-min(z)`` over vertices, mm.
    - ``max_opening_distance_mm``: largest straight-line distance of a vertex
      from rest, ``max sqrt(x^2 + y^2 + z^2)``, mm.
    - ``protrusion_mm``: ``max(x)``, mm anterior of rest.
    - ``retrusion_mm``: ``-min(x)``, mm posterior of rest (positive when the
      envelope reaches behind rest).
    - ``laterotrusion_left_mm``: ``max(y)``, mm to the subject's left.
    - ``laterotrusion_right_mm``: ``-min(y)``, mm to the subject's right.
    """
    v = np.asarray(mesh.vertices, dtype=float)
    return {
        "volume_cm3": float(mesh.volume) / 1000.0,
        "area_cm2": float(mesh.area) / 100.0,
        "max_opening_mm": float(-v[:, 2].min()),
        "max_opening_distance_mm": float(np.linalg.norm(v, axis=1).max()),
        "protrusion_mm": float(v[:, 0].max()),
        "retrusion_mm": float(-v[:, 0].min()),
        "laterotrusion_left_mm": float(v[:, 1].max()),
        "laterotrusion_right_mm": float(-v[:, 1].min()),
    }


# ---------------------------------------------------------------------------
# 2-D outlines
# ---------------------------------------------------------------------------


def _chain_loop(edges: np.ndarray) -> np.ndarray | None:
    """Order boundary edges into one simple loop of vertex indices, else None."""
    if len(edges) < 3:
        return None
    deg = np.bincount(edges.ravel())
    if np.any(deg[deg > 0] != 2):
        return None
    adj: dict[int, list[int]] = {}
    for a, b in edges.tolist():
        adj.setdefault(a, []).append(b)
        adj.setdefault(b, []).append(a)
    start = int(edges[0, 0])
    loop = [start]
    prev, cur = -1, start
    while True:
        a, b = adj[cur]
        nxt = b if a == prev else a
        if nxt == start:
            break
        loop.append(nxt)
        prev, cur = cur, nxt
        if len(loop) > len(edges):
            return None
    if len(loop) != len(edges):  # more than one loop
        return None
    return np.asarray(loop)


def _closed_ccw(poly: np.ndarray) -> np.ndarray:
    """Counter-clockwise polygon with the first vertex repeated at the end."""
    x, y = poly[:, 0], poly[:, 1]
    signed_area = 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
    if signed_area < 0:
        poly = poly[::-1]
    return np.vstack([poly, poly[:1]])


def projection_outline(
    points_mm: np.ndarray, plane: str, alpha_mm: float | None = OUTLINE_ALPHA_MM
) -> np.ndarray:
    """2-D outline (mm) of the points projected on an anatomical plane.

    Parameters
    ----------
    points_mm:
        (n, 3) points, mm, skull frame.
    plane:
        ``"sagittal"`` -> (x, z), ``"frontal"`` -> (y, z),
        ``"horizontal"`` -> (x, y).
    alpha_mm:
        Radius (mm) of the 2-D alpha shape used as a concave outline:
        Delaunay triangles with circumradius <= alpha are kept, holes are
        filled, the largest edge-connected piece is kept, and alpha grows by
        25% per step until the boundary is a single simple polygon (falling
        back to the 2-D convex hull). ``None`` gives the convex hull directly.

    Returns
    -------
    np.ndarray
        (k, 2) closed polygon in plane coordinates, counter-clockwise, with the
        first vertex repeated as the last row.
    """
    if plane not in PLANES:
        raise ValueError(f"plane must be one of {sorted(PLANES)}, got {plane!r}")
    pts3 = np.asarray(points_mm, dtype=float)
    if pts3.ndim != 2 or pts3.shape[1] != 3:
        raise ValueError(f"expected an (n, 3) array of points, got shape {pts3.shape}")
    pts = _clean_points(pts3[:, list(PLANES[plane])], 2)

    if alpha_mm is not None:
        if not (np.isfinite(alpha_mm) and alpha_mm > 0):
            raise ValueError(f"alpha_mm must be positive and finite, got {alpha_mm}")
        tri, radii, r_max, areas = _delaunay(pts)
        alpha = float(alpha_mm)
        while True:
            keep = _solid_subset(tri.neighbors, radii, alpha, areas)
            if np.any(keep):
                edges, _, _ = _boundary_facets(tri.simplices, tri.neighbors, keep, _TRI_EDGES)
                loop = _chain_loop(edges)
                if loop is not None:
                    return _closed_ccw(pts[loop])
            if alpha >= r_max:
                break
            alpha *= ALPHA_GROWTH

    hull = ConvexHull(pts)
    return _closed_ccw(pts[hull.vertices])


def projection_outlines(points_mm: np.ndarray,
                        alpha_mm: float | None = OUTLINE_ALPHA_MM) -> dict[str, np.ndarray]:
    """{plane: :func:`projection_outline`} of the points on each anatomical plane where their
    projection is not flat (a flat one, e.g. of a planar mesh, has no outline)."""
    out = {}
    for plane in PLANES:
        try:
            out[plane] = projection_outline(points_mm, plane, alpha_mm)
        except ValueError:  # degenerate projection: no outline
            pass
    return out


def midsagittal_section(mesh: trimesh.Trimesh) -> np.ndarray | None:
    """The envelope cut by the midsagittal plane y = 0, as a closed (n, 2) loop of (x, z) [mm]
    (the longest loop if the cut has several), or None where the plane misses the mesh.
    Posselt's sagittal figure is this section (the midline border movements); the sagittal
    projection also holds the lateral excursions, which stay higher at the same x."""
    section = mesh.section(plane_origin=(0.0, 0.0, 0.0), plane_normal=(0.0, 1.0, 0.0))
    if section is None:
        return None
    loops = [np.asarray(section.vertices)[e.points][:, [0, 2]] for e in section.entities]
    return max(loops, key=len) if loops else None


