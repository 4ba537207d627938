#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""Writes the small Gmsh 4.1 ASCII hex meshes used by the hostile-input and extremes tables.

    python3 tests/data/make_test_meshes.py        # rewrites tests/data/meshes/*.msh

Every mesh is a structured block of hexahedra on given node coordinates per axis, with the six
boundary planes tagged as physical surfaces xmin, xmax, ymin, ymax, zmin, zmax (the names the box
generator uses, so the advect base case's boundaries apply unchanged). The broken variants each
carry one defect; a $Comments section (skipped by the reader) says which.
"""
import os

HERE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "meshes")
PATCHES = ["xmin", "xmax", "ymin", "ymax", "zmin", "zmax"]


def block(xs, ys, zs):
    """Nodes, hexes (Gmsh node order) and tagged boundary quads of a structured block."""
    nx, ny, nz = len(xs), len(ys), len(zs)
    nid = lambda i, j, k: 1 + i + nx * (j + ny * k)
    nodes = [(nid(i, j, k), (xs[i], ys[j], zs[k])) for k in range(nz) for j in range(ny) for i in range(nx)]
    hexes = []
    for k in range(nz - 1):
        for j in range(ny - 1):
            for i in range(nx - 1):
                hexes.append([nid(i, j, k), nid(i + 1, j, k), nid(i + 1, j + 1, k), nid(i, j + 1, k),
                              nid(i, j, k + 1), nid(i + 1, j, k + 1), nid(i + 1, j + 1, k + 1), nid(i, j + 1, k + 1)])
    quads = {p: [] for p in PATCHES}
    for k in range(nz - 1):
        for j in range(ny - 1):
            quads["xmin"].append([nid(0, j, k), nid(0, j + 1, k), nid(0, j + 1, k + 1), nid(0, j, k + 1)])
            quads["xmax"].append([nid(nx - 1, j, k), nid(nx - 1, j + 1, k), nid(nx - 1, j + 1, k + 1), nid(nx - 1, j, k + 1)])
    for k in range(nz - 1):
        for i in range(nx - 1):
            quads["ymin"].append([nid(i, 0, k), nid(i + 1, 0, k), nid(i + 1, 0, k + 1), nid(i, 0, k + 1)])
            quads["ymax"].append([nid(i, ny - 1, k), nid(i + 1, ny - 1, k), nid(i + 1, ny - 1, k + 1), nid(i, ny - 1, k + 1)])
    for j in range(ny - 1):
        for i in range(nx - 1):
            quads["zmin"].append([nid(i, j, 0), nid(i + 1, j, 0), nid(i + 1, j + 1, 0), nid(i, j + 1, 0)])
            quads["zmax"].append([nid(i, j, nz - 1), nid(i + 1, j, nz - 1), nid(i + 1, j + 1, nz - 1), nid(i, j + 1, nz - 1)])
    return nodes, hexes, quads


def text(nodes, hexes, quads, comment, fmt="4.1 0 8", nan_node=None):
    lo = [min(p[d] for _, p in nodes) for d in range(3)]
    hi = [max(p[d] for _, p in nodes) for d in range(3)]
    box = " ".join(repr(v) for v in lo + hi)
    out = ["$MeshFormat", fmt, "$EndMeshFormat", "$Comments", comment, "$EndComments", "$PhysicalNames", "7"]
    out += ['2 %d "%s"' % (s + 1, p) for s, p in enumerate(PATCHES)] + ['3 7 "block"', "$EndPhysicalNames"]
    out += ["$Entities", "0 0 6 1"]
    out += ["%d %s 1 %d 0" % (s + 1, box, s + 1) for s in range(6)]
    out += ["1 %s 1 7 6 1 2 3 4 5 6" % box, "$EndEntities"]
    out += ["$Nodes", "1 %d 1 %d" % (len(nodes), max(t for t, _ in nodes)), "3 1 0 %d" % len(nodes)]
    out += [str(t) for t, _ in nodes]
    for t, p in nodes:
        out.append("nan 0 0" if t == nan_node else " ".join(repr(v) for v in p))
    out.append("$EndNodes")
    n_el = len(hexes) + sum(len(q) for q in quads.values())
    out += ["$Elements", "7 %d 1 %d" % (n_el, n_el)]
    tag = 1
    for s, p in enumerate(PATCHES):
        out.append("2 %d 3 %d" % (s + 1, len(quads[p])))
        for q in quads[p]:
            out.append(" ".join(str(v) for v in [tag] + q))
            tag += 1
    out.append("3 1 5 %d" % len(hexes))
    for h in hexes:
        out.append(" ".join(str(v) for v in [tag] + h))
        tag += 1
    out.append("$EndElements")
    return "\n".join(out) + "\n"


def write(name, body):
    with open(os.path.join(HERE, name), "w") as f:
        f.write(body)


def main():
    os.makedirs(HERE, exist_ok=True)
    unit = [0.0, 0.25, 0.5, 0.75, 1.0]
    nodes, hexes, quads = block(unit, [0.0, 0.5, 1.0], [0.0, 0.125])
    write("good_block.msh", text(nodes, hexes, quads, "4 x 2 x 1 hexes on the unit square, 0.125 thick: valid"))
    good = text(nodes, hexes, quads, "truncated copy of good_block.msh: cut inside $Elements")
    write("truncated.msh", good[: int(len(good) * 0.8)])
    write("empty.msh", "")
    write("truncated_header.msh", "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n1 40 1 40\n3 1 0 40\n1\n2\n")
    inv = [list(h) for h in hexes]
    inv[3] = inv[3][4:] + inv[3][:4]  # top and bottom swapped: negative volume
    write("inverted_cell.msh", text(nodes, inv, quads, "the 4th hex has its top and bottom faces swapped (inverted)"))
    dup = [list(h) for h in hexes] + [list(hexes[2])]
    write("duplicate_cell.msh", text(nodes, dup, quads, "the 3rd hex is listed twice: its faces are shared by 3 cells"))
    dq = {p: [list(q) for q in v] for p, v in quads.items()}
    dq["xmax"].append(list(quads["xmin"][0]))
    write("duplicate_face.msh",
          text(nodes, hexes, dq, "an xmin boundary quad is listed a second time, under the xmax surface"))
    write("nan_node.msh", text(nodes, hexes, quads, "node 5 has a NaN coordinate", nan_node=5))
    write("format_22.msh", text(nodes, hexes, quads, "declares the legacy 2.2 format", fmt="2.2 0 8"))
    write("surface_only.msh", text(nodes, [], quads, "boundary quads but no hexes (a surface mesh)"))
    bad_ref = [list(h) for h in hexes]
    bad_ref[0][0] = 999
    write("missing_node.msh", text(nodes, bad_ref, quads, "the 1st hex refers to node 999, which $Nodes lacks"))
    # Coincident cells the face-sharing test cannot see (no third cell shares their faces): a
    # one-hex block whose hex is listed again with its nodes rotated a quarter turn about z, and
    # the good block plus a copy of its 1st hex on duplicated nodes (same centroid and volume).
    n1, h1, q1 = block([0.0, 1.0], [0.0, 1.0], [0.0, 0.125])
    rot = [h1[0][i] for i in (1, 2, 3, 0, 5, 6, 7, 4)]
    write("coincident_cells.msh",
          text(n1, h1 + [rot], q1, "one hex listed twice, the copy's nodes in another order (same node set)"))
    base = max(t for t, _ in nodes)
    pos = dict(nodes)
    copy_nodes = [(base + i + 1, pos[n]) for i, n in enumerate(hexes[0])]
    copy_hex = [base + i + 1 for i in range(8)]
    write("coincident_copy_cell.msh",
          text(nodes + copy_nodes, hexes + [copy_hex], quads,
               "good_block.msh plus a copy of its 1st hex on 8 new nodes at the same points"))
    # Hostile: a physical (patch) name that would add a path component, a CSV column and markup.
    write("bad_patch_name.msh",
          text(nodes, hexes, quads, "the xmin patch is named x/min,<b>: not a valid name")
          .replace('2 1 "xmin"', '2 1 "x/min,<b>"'))
    # Extremes: neighbours with a 1e6 volume ratio (x widths 1e-2 and 1e-8), and 1000:1 cells.
    xs = [0.0, 1e-8]
    for _ in range(8):
        xs.append(xs[-1] + 1e-2)
    nodes, hexes, quads = block(xs, [0.0, 1e-2], [0.0, 1e-2])
    write("graded_volume_ratio_1e6.msh",
          text(nodes, hexes, quads, "9 hexes along x: the first is 1e-8 m wide next to 1e-2 m (volume ratio 1e6)"))
    xs = [0.0]
    while len(xs) < 9:
        xs.append(xs[-1] + (1e-8 if len(xs) % 2 else 1e-2))
    nodes, hexes, quads = block(xs, [0.0, 1e-2], [0.0, 1e-2])
    write("alternating_volume_ratio_1e6.msh",
          text(nodes, hexes, quads, "8 hexes along x alternating 1e-8 m and 1e-2 m wide (volume ratio 1e6)"))


if __name__ == "__main__":
    main()
