"""Load one garmentgen data point and reproject its point clouds onto its front render.

Needs only numpy and pillow. Usage:

    python3 docs/examples/load_data_point.py <dataset> <sample_id> [overlay.png]

Reads the draped mesh drapes/<id>/drape.ply and its box mesh meshes/<id>/box_mesh.ply (binary
PLY: the drape has the box mesh's vertex and face order, the box mesh a UV per face corner) and
checks that they line up. Reads renders/<id>/render_front.png and cameras.json, points/<id>/points.ply (and scan.ply where
the points stage made one), projects every point with the front camera's K, R, t (OpenCV's
convention, world in metres; the clouds are in cm), and prints where the points land: inside
the image, and on the figure (a pixel that is not transparent). Where the renders stage made the
depth and mask maps (`[stages.renders] maps`), it also reads them and prints how many of the
points that land in the image are seen there (the depth map's depth within a centimetre of the
point's), and how many of those land on the garment in the mask. With a third argument it writes
the render with the projected points drawn over it (panel colours from the `panel` label).
"""

import json
import sys
from pathlib import Path

import numpy as np
from PIL import Image

PLY_TYPES = {"float": "<f4", "int": "<i4", "short": "<i2", "char": "i1", "uchar": "u1", "double": "<f8"}


def read_ply(path):
    """A binary little-endian PLY point cloud: its columns by name and its header comments."""
    data = Path(path).read_bytes()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode("ascii").splitlines()
    assert header[1] == "format binary_little_endian 1.0", header[1]
    count, fields, comments = 0, [], []
    for line in header:
        words = line.split()
        if words[0] == "element" and words[1] == "vertex":
            count = int(words[2])
        elif words[0] == "property":
            fields.append((words[2], PLY_TYPES[words[1]]))
        elif words[0] == "comment":
            comments.append(line[len("comment "):])
    return np.frombuffer(data, dtype=np.dtype(fields), count=count, offset=end), comments


def read_ply_mesh(path):
    """A binary little-endian PLY triangle mesh as garmentgen writes it: vertices (n, 3) and
    faces (m, 3), and each face corner's UV (m, 3, 2) where the file has `texcoord`."""
    data = Path(path).read_bytes()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode("ascii").splitlines()
    assert header[1] == "format binary_little_endian 1.0", header[1]
    counts = {w[1]: int(w[2]) for w in (l.split() for l in header) if w[0] == "element"}
    face = [("n", "u1"), ("v", "<i4", (3,))]
    if "property list uchar float texcoord" in header:
        face += [("nt", "u1"), ("uv", "<f4", (3, 2))]
    vertices = np.frombuffer(data, dtype="<f4", count=3 * counts["vertex"], offset=end)
    faces = np.frombuffer(data, dtype=np.dtype(face), count=counts["face"], offset=end + vertices.nbytes)
    assert (faces["n"] == 3).all(), "triangles only"
    uv = faces["uv"] if "uv" in faces.dtype.names else None
    return vertices.reshape(-1, 3), faces["v"], uv


def project(camera, points_cm):
    """Pixels (column, row; (0, 0) the centre of the top-left pixel) and depths (m)."""
    K, R, t = (np.array(camera[k]) for k in ("K", "R", "t"))
    x = (points_cm / 100.0) @ R.T + t
    uv = (x @ K.T)[:, :2] / x[:, 2:3]
    return uv, x[:, 2]


def main(root, sample, overlay=None):
    root = Path(root)
    drape_path, box_path = root / "drapes" / sample / "drape.ply", root / "meshes" / sample / "box_mesh.ply"
    if drape_path.exists() and box_path.exists():
        drape, faces, _ = read_ply_mesh(drape_path)
        box, box_faces, uv = read_ply_mesh(box_path)
        moved = np.linalg.norm(drape - box, axis=1)
        print(
            f"drape.ply: {len(drape)} vertices, {len(faces)} faces, the box mesh's: "
            f"{len(box) == len(drape) and bool((faces == box_faces).all())}; vertices moved "
            f"{np.median(moved):.1f} cm (median) from the box mesh; its UVs in [0, 1]: "
            f"{bool(((uv >= 0) & (uv <= 1)).all())}"
        )
    cameras = json.loads((root / "renders" / sample / "cameras.json").read_text())
    front = cameras["views"]["front"]
    image = np.asarray(Image.open(root / "renders" / sample / front["image"]).convert("RGBA"))
    h, w = image.shape[:2]
    assert (w, h) == (cameras["width"], cameras["height"])
    drawn = []
    for name in ("points.ply", "scan.ply"):
        path = root / "points" / sample / name
        if not path.exists():
            continue
        cloud, comments = read_ply(path)
        xyz = np.stack([cloud["x"], cloud["y"], cloud["z"]], axis=1).astype(np.float64)
        uv, depth = project(front, xyz)
        px = np.rint(uv).astype(int)
        inside = (depth > 0) & (px[:, 0] >= 0) & (px[:, 0] < w) & (px[:, 1] >= 0) & (px[:, 1] < h)
        on_figure = np.zeros(len(xyz), dtype=bool)
        on_figure[inside] = image[px[inside, 1], px[inside, 0], 3] > 0
        panels = next(c for c in comments if c.startswith("panels ")).split()[1:]
        print(
            f"{name}: {len(xyz)} points, {len(panels)} panels; "
            f"{inside.mean():.1%} inside the {w}x{h} front image, "
            f"{on_figure.sum() / max(inside.sum(), 1):.1%} of those on the figure"
        )
        if "depth" in front and "mask" in front:
            # 16-bit PNG, millimetres along the camera's axis (0: nothing seen); 0/1/2 mask
            depth_mm = np.asarray(Image.open(root / "renders" / sample / front["depth"]), dtype=np.float64)
            mask = np.asarray(Image.open(root / "renders" / sample / front["mask"]))
            seen_depth = depth_mm[px[inside, 1], px[inside, 0]] / 1000.0
            seen = np.abs(seen_depth - depth[inside]) < 0.01
            garment = mask[px[inside, 1], px[inside, 0]][seen] == 2
            print(
                f"  with the depth map: {seen.mean():.1%} of those seen from the front camera, "
                f"{garment.mean() if seen.any() else 0:.1%} of the seen on the garment's mask"
            )
        drawn.append((px[inside], cloud["panel"][inside]))
    if overlay:
        out = Image.fromarray(image).copy()
        pixels = out.load()
        rng = np.random.default_rng(0)
        colours = rng.integers(0, 256, size=(256, 3))
        for px, panel in drawn[:1]:
            for (c, r), p in zip(px, panel):
                pixels[int(c), int(r)] = (*map(int, colours[p % 256]), 255)
        out.save(overlay)
        print(f"wrote {overlay}")


if __name__ == "__main__":
    if len(sys.argv) not in (3, 4):
        sys.exit(__doc__)
    main(*sys.argv[1:])
