#!/usr/bin/env python3
"""Writes the seed corpora of the fuzz targets (fuzz/corpus/<target>/, committed).

Valid inputs come from a small synthetic scene (`sparseview synth`, 64x48 pixels, so that every
file stays a few kilobytes); broken inputs are hand-written edge cases next to them. Files whose
name starts with "crash-" or "regress-" are the inputs of bugs the fuzzers found (kept by this
script, never rewritten). Never copies anything from the real data sets.

  fuzz/make_corpus.py [--sparseview build/bin/sparseview]
"""
import argparse
import io
import json
import os
import pathlib
import shutil
import struct
import subprocess
import tarfile
import tempfile
import zlib

ROOT = pathlib.Path(__file__).resolve().parent / "corpus"
SEP = b"\n=====\n"  # fuzz_support.h kPartSeparator


def compact(doc):
    return json.dumps(doc, separators=(",", ":"), sort_keys=True).encode()


class Corpus:
    def __init__(self, name):
        self.dir = ROOT / name
        self.dir.mkdir(parents=True, exist_ok=True)
        for f in self.dir.iterdir():
            if not f.name.startswith(("crash-", "regress-")):
                f.unlink()

    def add(self, name, data):
        if isinstance(data, str):
            data = data.encode()
        (self.dir / name).write_bytes(data)


def synth(sparseview, out, *extra):
    subprocess.run([sparseview, "synth", "--out", str(out), "--preset", "planar", "--views", "3",
                    "--size", "64x48", "--focal", "60", *extra], check=True,
                   stdout=subprocess.DEVNULL)


def rounded(doc, digits=3):
    if isinstance(doc, float):
        return round(doc, digits)
    if isinstance(doc, list):
        return [rounded(d, digits) for d in doc]
    if isinstance(doc, dict):
        return {k: rounded(v, digits) for k, v in doc.items()}
    return doc


def scene_json(scene_dir):
    c = Corpus("scene_json")
    doc = rounded(json.loads((scene_dir / "scene.json").read_text()))
    c.add("synth_planar.json", compact(doc))
    small = {"format": "sparseview-scene", "version": 1, "name": "two", "views": [
        {"image": "images/000.png", "width": 64, "height": 48,
         "points": [{"id": 0, "x": 1, "y": 2}, {"id": 1, "x": 60, "y": 2}], "edges": [[0, 1]]},
        {"image": "images/001.png", "width": 64, "height": 48,
         "points": [{"id": 0, "x": 3, "y": 2}, {"id": 1, "x": 61, "y": 3}], "edges": []}]}
    c.add("two_views.json", compact(small))
    c.add("truncated.json", compact(doc)[:200])
    c.add("not_object.json", "[1,2,3]")
    c.add("empty.json", "")
    variants = {
        "version_string": ("version", "1"), "version_2": ("version", 2),
        "format_other": ("format", "other"), "views_object": ("views", {}),
        "name_number": ("name", 7), "no_views": ("views", []),
        "one_view": ("views", small["views"][:1]),
    }
    for name, (key, value) in variants.items():
        d = json.loads(json.dumps(small))
        d[key] = value
        c.add(name + ".json", compact(d))
    view_variants = {
        "width_negative": ("width", -1), "width_float": ("width", 64.5),
        "width_huge": ("width", 1 << 40), "image_absolute": ("image", "/etc/passwd"),
        "image_dotdot": ("image", "../x.png"), "points_object": ("points", {}),
        "point_array": ("points", [[0, 1, 2]]), "point_string_id": ("points", [{"id": "0", "x": 1, "y": 2}]),
        "point_negative_id": ("points", [{"id": -1, "x": 1, "y": 2}]),
        "point_huge_x": ("points", [{"id": 0, "x": 1e308, "y": 2}]),
        "point_duplicate": ("points", [{"id": 0, "x": 1, "y": 2}, {"id": 0, "x": 3, "y": 4}]),
        "edge_unknown": ("edges", [[0, 9]]), "edge_self": ("edges", [[0, 0]]),
        "edge_triple": ("edges", [[0, 1, 1]]), "edge_float": ("edges", [[0.5, 1]]),
        "edges_string": ("edges", "0-1"),
    }
    for name, (key, value) in view_variants.items():
        d = json.loads(json.dumps(small))
        d["views"][0][key] = value
        c.add(name + ".json", compact(d))
    # Texts that ParseSceneText splits at the "views" array, or must not: the split and the whole
    # parse have to agree on every one (the target aborts where they differ).
    for name, text in split_variants(compact(small)).items():
        c.add(name + ".json", text)


def split_variants(text):
    text = text.decode()
    views_at = text.index('"views":') + len('"views":')
    body = text[views_at:]
    return {
        "split_trailing_comma": text[:-2] + ",]}",
        "split_leading_comma": text[:views_at] + "[," + body[1:],
        "split_double_comma": text.replace("},{", "},,{", 1),
        "split_two_views_keys": text[:-1] + ',"views":[]}',
        "split_escaped_key": text.replace('"views"', '"vi\\u0065ws"'),
        "split_views_in_string": text.replace('"name":"two"', '"name":"\\"views\\":[[["'),
        "split_spaces": text.replace("[{", "[ \n {").replace("},{", "} ,\t{").replace("}]}", "} ] }"),
        "split_number_view": text[:views_at] + "[7," + body[1:],
        "split_trailing_text": text + " x",
        "split_second_object": text + '{"views":[]}',
        "split_unclosed_string": text[:-4] + '"',
        "split_view_overflow": text.replace('"x":1,', '"x":1e999,', 1),
    }


SMALL_SEEDS = {"width": 64, "height": 48, "seeds": [
    {"id": 0, "x": 2, "y": 2}, {"id": 1, "x": 60, "y": 3}, {"id": 2, "x": 59, "y": 44},
    {"id": 3, "x": 2, "y": 45}]}


def request_body(scene_dir):
    c = Corpus("request_body")
    seeds = rounded(json.loads((scene_dir / "novel" / "000.seeds.json").read_text()))
    c.add("synth_seeds.json", compact(seeds))
    c.add("seeds.json", compact(SMALL_SEEDS))
    d = dict(SMALL_SEEDS, sources=[0, 1], method="paper", format="jpeg", quality=80,
             overlay="triangles,gaps", background="#102030")
    c.add("render_all_options.json", compact(d))
    c.add("render_overlay_array.json", compact(dict(SMALL_SEEDS, overlay=["epipolar"])))
    c.add("view_request.json", compact({"view": {"between": [0, 1], "t": 0.5}, "format": "png"}))
    bad = {
        "unknown_field": dict(SMALL_SEEDS, colour=1),
        "seeds_and_view": dict(SMALL_SEEDS, view={"blend": [1, 0]}),
        "width_zero": dict(SMALL_SEEDS, width=0), "width_big": dict(SMALL_SEEDS, width=1 << 20),
        "height_string": dict(SMALL_SEEDS, height="48"),
        "seed_unknown_id": dict(SMALL_SEEDS, seeds=[{"id": 99, "x": 1, "y": 1}]),
        "seed_duplicate": dict(SMALL_SEEDS, seeds=[{"id": 0, "x": 1, "y": 1}] * 2),
        "seed_far": dict(SMALL_SEEDS, seeds=[{"id": 0, "x": 1e12, "y": 1}]),
        "seed_float_id": dict(SMALL_SEEDS, seeds=[{"id": 0.5, "x": 1, "y": 1}]),
        "seed_missing_y": dict(SMALL_SEEDS, seeds=[{"id": 0, "x": 1}]),
        "seeds_object": dict(SMALL_SEEDS, seeds={}),
        "sources_empty": dict(SMALL_SEEDS, sources=[]),
        "sources_duplicate": dict(SMALL_SEEDS, sources=[1, 1]),
        "sources_past_views": dict(SMALL_SEEDS, sources=[5]),
        "sources_negative": dict(SMALL_SEEDS, sources=[-1]),
        "method_number": dict(SMALL_SEEDS, method=3),
        "format_gif": dict(SMALL_SEEDS, format="gif"),
        "quality_101": dict(SMALL_SEEDS, quality=101), "quality_float": dict(SMALL_SEEDS, quality=7.5),
        "overlay_unknown": dict(SMALL_SEEDS, overlay="all"),
        "overlay_number": dict(SMALL_SEEDS, overlay=[1]),
        "background_bad": dict(SMALL_SEEDS, background="#12345"),
        "background_array": dict(SMALL_SEEDS, background=[1, 2, 3]),
    }
    for name, doc in bad.items():
        c.add(name + ".json", compact(doc))
    c.add("not_object.json", "[]")
    c.add("invalid_json.json", '{"width": 64,')
    c.add("deep_nesting.json", '{"format":' + "[" * 500 + "]" * 500 + "}")


def view_spec():
    c = Corpus("view_spec")
    views = {
        "between": {"between": [0, 1], "t": 0.5},
        "between_rectified": {"between": [2, 0], "t": -0.5, "method": "rectified"},
        "blend": {"blend": [0.25, 0.25, 0.5, 0]},
        "camera": {"camera": {"relative_to": 0, "rotation": [[1, 0, 0], [0, 1, 0], [0, 0, 1]],
                              "translation": [0.1, 0, 0], "unit_view": 1, "focal_px": 700}},
        "orbit": {"orbit": {"from": 1, "azimuth_deg": 10, "elevation_deg": 5, "dolly": 0.2,
                            "pan": [1, 2]}},
    }
    for name, v in views.items():
        c.add(name + ".json", compact({"view": v}))
        c.add(name + "_sized.json", compact({"width": 64, "height": 48, "view": v, "sources": [0, 1],
                                             "method": "paper"}))
    c.add("path.json", compact({"fps": 12, "width": 64, "height": 48, "crf": 23, "keyframes": [
        {"time": 0, "view": views["between"]}, {"time": 1.5, "view": {"between": [0, 1], "t": 1}},
        {"time": 2, "view": views["orbit"]}]}))
    c.add("path_cameras.json", compact({"keyframes": [
        {"time": 0, "view": views["camera"]}, {"time": 1, "view": views["camera"]}]}))
    bad = {
        "between_no_t": {"view": {"between": [0, 1]}},
        "between_t_string": {"view": {"between": [0, 1], "t": "x"}},
        "between_past_views": {"view": {"between": [0, 9], "t": 0.5}},
        "between_same": {"view": {"between": [1, 1], "t": 0.5}},
        "between_t_big": {"view": {"between": [0, 1], "t": 1e300}},
        "blend_sum": {"view": {"blend": [0.5, 0.6, 0]}},
        "blend_long": {"view": {"blend": [0.2] * 5}},
        "camera_focal_only": {"view": {"camera": {"relative_to": 0, "focal": 700}}},
        "camera_not_rotation": {"view": {"camera": {"relative_to": 0,
                                                    "rotation": [[1, 0, 0], [0, 1, 0], [0, 0, 2]]}}},
        "camera_rotation_ragged": {"view": {"camera": {"relative_to": 0, "rotation": [[1, 0], [0, 1]]}}},
        "orbit_elevation_90": {"view": {"orbit": {"from": 0, "elevation_deg": 95}}},
        "two_kinds": {"view": {"blend": [1, 0], "between": [0, 1], "t": 0}},
        "unknown_field": {"view": {"between": [0, 1], "t": 0.5}, "colour": 1},
        "width_only": {"width": 10, "view": {"blend": [1, 0, 0, 0]}},
        "sources_repeat": {"view": {"blend": [1, 0, 0, 0]}, "sources": [0, 0]},
        "path_one_keyframe": {"keyframes": [{"time": 0, "view": {"blend": [1, 0, 0, 0]}}]},
        "path_time_decreasing": {"keyframes": [{"time": 1, "view": {"blend": [1, 0, 0, 0]}},
                                               {"time": 0, "view": {"blend": [0, 1, 0, 0]}}]},
        "path_fps_zero": {"fps": 0, "keyframes": [{"time": 0, "view": {"blend": [1, 0, 0, 0]}},
                                                  {"time": 1, "view": {"blend": [0, 1, 0, 0]}}]},
        "path_long": {"fps": 1e9, "keyframes": [{"time": 0, "view": {"blend": [1, 0, 0, 0]}},
                                                {"time": 86400, "view": {"blend": [0, 1, 0, 0]}}]},
    }
    for name, doc in bad.items():
        c.add(name + ".json", compact(doc))
    c.add("not_object.json", '"view"')


def tar_member(tf, name, data=b"", **kw):
    info = tarfile.TarInfo(name)
    for k, v in kw.items():
        setattr(info, k, v)
    if info.type in (tarfile.REGTYPE, tarfile.AREGTYPE):
        info.size = len(data)
        tf.addfile(info, io.BytesIO(data))
    else:
        tf.addfile(info)


def make_tar(members, fmt=tarfile.USTAR_FORMAT):
    buf = io.BytesIO()
    with tarfile.open(fileobj=buf, mode="w", format=fmt) as tf:
        for m in members:
            tar_member(tf, *m[:2], **(m[2] if len(m) > 2 else {}))
    data = buf.getvalue()  # Without tarfile's padding to 10 KiB records: two zero blocks end it.
    end = len(data.rstrip(b"\0"))
    return data[:(end + 511) // 512 * 512] + b"\0" * 1024


def scene_tar(scene_dir):
    c = Corpus("scene_tar")
    scene = compact(rounded(json.loads((scene_dir / "scene.json").read_text())))[:600]
    png = (scene_dir / "images" / "000.png").read_bytes()
    d = {"type": tarfile.DIRTYPE, "mode": 0o755}
    c.add("scene.tar", make_tar([("./", b"", d), ("./scene.json", scene),
                                 ("./images/", b"", d), ("./images/000.png", png[:300])]))
    c.add("gnu_longname.tar", make_tar([("a/" * 60 + "f.txt", b"long")], tarfile.GNU_FORMAT))
    c.add("pax_path.tar", make_tar([("dir/" + "é" * 40 + ".json", b"{}")], tarfile.PAX_FORMAT))
    c.add("dotdot.tar", make_tar([("../evil", b"x")]))
    c.add("absolute.tar", make_tar([("/tmp/evil", b"x")]))
    c.add("symlink.tar", make_tar([("link", b"", {"type": tarfile.SYMTYPE, "linkname": "/etc"}),
                                   ("link/passwd", b"x")]))
    c.add("hardlink.tar", make_tar([("a", b"x"), ("b", b"", {"type": tarfile.LNKTYPE, "linkname": "a"})]))
    c.add("device.tar", make_tar([("dev", b"", {"type": tarfile.CHRTYPE, "devmajor": 1, "devminor": 3})]))
    c.add("fifo.tar", make_tar([("fifo", b"", {"type": tarfile.FIFOTYPE})]))
    c.add("duplicate.tar", make_tar([("a.txt", b"1"), ("a.txt", b"2")]))
    c.add("file_then_dir.tar", make_tar([("a", b"1"), ("a/b", b"2")]))
    c.add("deep.tar", make_tar([("d/" * 20 + "f", b"x")]))
    c.add("backslash.tar", make_tar([("a\\b", b"x")]))
    good = make_tar([("scene.json", b"{}")])
    c.add("truncated_header.tar", good[:300])
    c.add("truncated_data.tar", good[:515])
    bad = bytearray(good)
    bad[148:156] = b"0000000\0"
    c.add("bad_checksum.tar", bytes(bad))
    big = bytearray(good)  # Size field 77777777777 (8 GiB) with the checksum fixed up.
    big[124:136] = b"77777777777\0"
    big[148:156] = b"        "
    big[148:156] = ("%06o\0 " % sum(big[:512])).encode()
    c.add("huge_size.tar", bytes(big))
    c.add("empty.tar", b"")
    c.add("zeros.tar", b"\0" * 1024)


def vgg(vgg_dir):
    t = Corpus("vgg_table")
    for sel, name in ((0, "001.corners"), (1, "001.lines"), (2, "001.P")):
        text = (vgg_dir / "2D" / name).read_bytes()
        if sel != 2:
            text = b"\n".join(text.split(b"\n")[:12]) + b"\n"
        t.add(name.replace("001.", "synth_"), bytes([sel]) + text)
    cases = {
        "blank_between": b"1 2\n\n3 4\n", "ragged": b"1 2\n3 4 5\n", "nan": b"nan 2\n",
        "inf": b"1 inf\n", "overflow": b"1e999 2\n", "hex": b"0x10 2\n", "plus": b"+1 -2\n",
        "crlf": b"1 2\r\n3 4\r\n", "nul": b"1 2\0\n", "trailing_blank": b"1 2\n\n\n",
        "tabs": b"\t1\t2\t\n", "one_column": b"1\n2\n", "comma": b"1,2\n", "letters": b"x y\n",
        "long_token": b"1" * 400 + b" 2\n", "denormal": b"4.9e-324 -0\n", "empty": b"",
        "only_blank": b"\n \n\t\n", "no_newline": b"1 2", "dot": b". 2\n",
    }
    for name, text in cases.items():
        t.add(name, b"\0" + text)
    t.add("P_3x3", b"\2" + b"1 0 0\n0 1 0\n0 0 1\n")
    t.add("lines_short", b"\1" + b"1 2 3\n")
    m = Corpus("vgg_tracks")
    text = (vgg_dir / "2D" / "nview-corners").read_bytes()
    m.add("synth_nview", b"\n".join(text.split(b"\n")[:15]) + b"\n")
    cases = {
        "stars": b"* 1 2\n0 * *\n", "negative": b"-1 2\n", "huge": b"99999999999999999999 1\n",
        "int64_max": b"9223372036854775807 0\n", "float": b"1.0 2\n", "plus": b"+1 2\n",
        "star_glued": b"*1 2\n", "ragged": b"1 2\n3\n", "blank_between": b"1 2\n\n3 4\n",
        "crlf": b"1 *\r\n", "empty": b"", "nul": b"\0", "leading_zeros": b"007 010\n",
    }
    for name, text in cases.items():
        m.add(name, text)


def colmap_model():
    """A consistent two-image model (COLMAP doc/format.rst), text and binary."""
    cameras = [(1, "PINHOLE", 1, 64, 48, [60.0, 60.0, 32.0, 24.0]),
               (2, "SIMPLE_RADIAL", 2, 64, 48, [60.0, 32.0, 24.0, 0.01])]
    images = [(1, [1, 0, 0, 0], [0, 0, 0], 1, "000.png", [(10.5, 20.5, 1), (30.5, 40.5, -1)]),
              (2, [0.99, 0.1, 0, 0], [0.1, 0, 0], 2, "001.png", [(11.5, 21.5, 1), (31.5, 41.5, 2)])]
    points = [(1, [0.1, 0.2, 3.0], (255, 0, 0), 0.5, [(1, 0), (2, 0)]),
              (2, [0.3, 0.1, 3.5], (0, 255, 0), 0.25, [(2, 1)])]
    cam_txt = "# Camera list\n" + "".join(
        f"{i} {m} {w} {h} {' '.join(repr(p) for p in ps)}\n" for i, m, _, w, h, ps in cameras)
    img_txt = "# Image list\n"
    for i, q, t, cam, name, pts in images:
        img_txt += f"{i} {' '.join(map(str, q))} {' '.join(map(str, t))} {cam} {name}\n"
        img_txt += " ".join(f"{x} {y} {p}" for x, y, p in pts) + "\n"
    pts_txt = "# 3D point list\n" + "".join(
        f"{i} {' '.join(map(str, xyz))} {r} {g} {b} {e} {' '.join(f'{a} {k}' for a, k in tr)}\n"
        for i, xyz, (r, g, b), e, tr in points)
    cam_bin = struct.pack("<Q", len(cameras)) + b"".join(
        struct.pack("<IiQQ", i, mid, w, h) + struct.pack(f"<{len(ps)}d", *ps)
        for i, _, mid, w, h, ps in cameras)
    img_bin = struct.pack("<Q", len(images))
    for i, q, t, cam, name, pts in images:
        img_bin += struct.pack("<I4d3dI", i, *q, *t, cam) + name.encode() + b"\0"
        img_bin += struct.pack("<Q", len(pts)) + b"".join(
            struct.pack("<ddQ", x, y, p & 0xFFFFFFFFFFFFFFFF) for x, y, p in pts)
    pts_bin = struct.pack("<Q", len(points)) + b"".join(
        struct.pack("<Q3dBBBdQ", i, *xyz, r, g, b, e, len(tr)) +
        b"".join(struct.pack("<II", a, k) for a, k in tr)
        for i, xyz, (r, g, b), e, tr in points)
    return (cam_txt.encode(), img_txt.encode(), pts_txt.encode()), (cam_bin, img_bin, pts_bin)


def colmap():
    (ct, it, pt), (cb, ib, pb) = colmap_model()
    t = Corpus("colmap_text")
    t.add("valid", SEP.join([ct, it, pt]))
    t.add("no_points", SEP.join([ct, it, b""]))
    edits = {
        "unknown_model": (0, b"PINHOLE", b"FISHEYE9"), "few_params": (0, b" 32.0 24.0\n2", b"\n2"),
        "unknown_camera": (1, b" 1 000.png", b" 7 000.png"),
        "duplicate_image": (1, b"\n2 0.99", b"\n1 0.99"),
        "track_unknown_image": (2, b"(2, 1)", b"(9, 1)"), "bad_number": (0, b"64 48", b"64 4x8"),
        "odd_points2d": (1, b"30.5 40.5 -1", b"30.5 40.5"),
        "track_out_of_range": (2, b"2 1\n", b"2 7\n"), "nan": (2, b"0.1 0.2 3.0", b"nan 0.2 3.0"),
        "negative_width": (0, b"64 48", b"-64 48"), "huge_id": (0, b"\n1 PINHOLE", b"\n4294967296 PINHOLE"),
    }
    for name, (part, old, new) in edits.items():
        parts = [ct, it, pt]
        parts[part] = parts[part].replace(old, new)
        t.add(name, SEP.join(parts))
    t.add("empty", b"")
    b = Corpus("colmap_binary")
    b.add("valid", SEP.join([cb, ib, pb]))
    b.add("truncated_cameras", SEP.join([cb[:20], ib, pb]))
    b.add("truncated_images", SEP.join([cb, ib[:-5], pb]))
    b.add("truncated_points", SEP.join([cb, ib, pb[:-3]]))
    huge = struct.pack("<Q", 1 << 62)
    b.add("huge_camera_count", SEP.join([huge + cb[8:], ib, pb]))
    b.add("huge_points2d_count", SEP.join([cb, ib[:ib.index(b"000.png\0") + 8] + huge, pb]))
    b.add("huge_track", SEP.join([cb, ib, pb[:8 + 8 + 24 + 3 + 8] + huge]))
    bad_model = bytearray(cb)
    bad_model[12:16] = struct.pack("<i", 99)
    b.add("unknown_model_id", SEP.join([bytes(bad_model), ib, pb]))
    b.add("unterminated_name", SEP.join([cb, ib[:ib.index(b"000.png")] + b"000.png", pb]))
    b.add("empty", b"")


HEAD = b"GET /v1/scenes HTTP/1.1\r\nHost: x\r\n\r\n"


def http_head():
    c = Corpus("http_head")
    body = compact(SMALL_SEEDS)
    reqs = {
        "get": HEAD,
        "post_length": b"POST /v1/scenes/demo/render HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer t\r\n"
                       b"Content-Type: application/json\r\nContent-Length: %d\r\n\r\n%s" % (len(body), body),
        "chunked": b"POST /v1/scenes/demo/transfer HTTP/1.1\r\nTransfer-Encoding: chunked\r\n\r\n"
                   b"5\r\n{\"a\":\r\n3;ext=1\r\n 1}\r\n0\r\nTrailer: x\r\n\r\n",
        "expect": b"PUT /v1/scenes/demo HTTP/1.1\r\nExpect: 100-continue\r\nContent-Length: 3\r\n\r\nabc",
        "repeated_headers": b"GET /v1/health HTTP/1.1\r\nX-A: 1\r\nx-a: 2\r\nX-Request-Id: abc\r\n\r\n",
        "http10": b"GET / HTTP/1.0\r\n\r\n",
        "pipelined": HEAD + HEAD,
        "query": b"GET /v1/scenes/demo/views/0/image?size=64x48&x=%41 HTTP/1.1\r\n\r\n",
        "percent_path": b"GET /v1/scenes/%2e%2e/x HTTP/1.1\r\n\r\n",
        "absolute_target": b"GET http://h/v1/scenes HTTP/1.1\r\n\r\n",
        "obs_fold": b"GET / HTTP/1.1\r\nX: a\r\n b\r\n\r\n",
        "bad_chunk": b"POST /v1/scenes/a/render HTTP/1.1\r\nTransfer-Encoding: chunked\r\n\r\nzz\r\n",
        "huge_chunk": b"POST /v1/scenes/a/render HTTP/1.1\r\nTransfer-Encoding: chunked\r\n\r\nffffffffffffffff\r\n",
        "two_lengths": b"POST / HTTP/1.1\r\nContent-Length: 1\r\nContent-Length: 2\r\n\r\nab",
        "length_and_chunked": b"POST / HTTP/1.1\r\nContent-Length: 1\r\nTransfer-Encoding: chunked\r\n\r\n0\r\n\r\n",
        "negative_length": b"POST / HTTP/1.1\r\nContent-Length: -1\r\n\r\n",
        "big_header": b"GET / HTTP/1.1\r\nX: " + b"a" * 17000 + b"\r\n\r\n",
        "lf_only": b"GET / HTTP/1.1\nHost: x\n\n",
        "bad_method": b"G(T / HTTP/1.1\r\n\r\n", "bad_version": b"GET / HTTP/2.0\r\n\r\n",
        "nul_in_target": b"GET /v1/\0 HTTP/1.1\r\n\r\n", "empty": b"",
        "double_slash": b"DELETE //v1//scenes/ HTTP/1.1\r\n\r\n",
    }
    for name, r in reqs.items():
        c.add(name, b"\0" + r)
    c.add("get_bytewise", b"\1" + HEAD)
    c.add("post_chunks_of_7", b"\7" + reqs["post_length"])


def png_chunk(kind, data):
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))


def png(w, h, color_type, depth, rows=None, palette=None, declared=None):
    channels = {0: 1, 2: 3, 3: 1, 4: 2, 6: 4}[color_type]
    stride = (w * channels * depth + 7) // 8
    raw = rows if rows is not None else b"".join(
        b"\0" + bytes((x * 37 + y * 11) & 0xFF for x in range(stride)) for y in range(h))
    dw, dh = declared or (w, h)
    out = b"\x89PNG\r\n\x1a\n" + png_chunk(b"IHDR", struct.pack(">IIBBBBB", dw, dh, depth, color_type, 0, 0, 0))
    if color_type == 3:
        out += png_chunk(b"PLTE", palette or bytes(range(48)))
    return out + png_chunk(b"IDAT", zlib.compress(raw)) + png_chunk(b"IEND", b"")


def with_exif(jpeg, orientation):
    tiff = b"MM\0*" + struct.pack(">I", 8) + struct.pack(">H", 1) + struct.pack(">HHIHH", 0x0112, 3, 1, orientation, 0) + b"\0\0\0\0"
    app1 = b"Exif\0\0" + tiff
    return jpeg[:2] + b"\xFF\xE1" + struct.pack(">H", len(app1) + 2) + app1 + jpeg[2:]


def image(sparseview, scene_dir, work):
    c = Corpus("image")
    c.add("synth.png", (scene_dir / "images" / "000.png").read_bytes())
    jpg = work / "small.jpg"
    subprocess.run([sparseview, "render", str(scene_dir), "--seeds", str(scene_dir / "novel" / "000.seeds.json"),
                    "--out", str(jpg), "--size", "16x12", "--quality", "50", "--msaa", "1"],
                   check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    j = jpg.read_bytes()
    c.add("render.jpg", j)
    c.add("exif_6.jpg", with_exif(j, 6))
    c.add("exif_3.jpg", with_exif(j, 3))
    c.add("exif_bad.jpg", with_exif(j, 99)[:40] + j[2:])
    c.add("truncated.jpg", j[: len(j) // 2])
    c.add("no_eoi.jpg", j[:-2])
    c.add("grey8.png", png(5, 4, 0, 8))
    c.add("grey16.png", png(5, 4, 0, 16))
    c.add("grey1.png", png(9, 3, 0, 1))
    c.add("rgb.png", png(4, 3, 2, 8))
    c.add("rgb16.png", png(3, 2, 2, 16))
    c.add("palette.png", png(4, 4, 3, 4))
    c.add("grey_alpha.png", png(3, 3, 4, 8))
    c.add("rgba.png", png(3, 3, 6, 8))
    c.add("truncated.png", png(8, 8, 2, 8)[:60])
    c.add("huge_declared.png", png(2, 2, 2, 8, declared=(100000, 100000)))
    c.add("zero_size.png", png(1, 1, 0, 8, declared=(0, 5)))
    c.add("short_rows.png", png(8, 8, 2, 8, rows=b"\0\1\2"))
    c.add("p5.pgm", b"P5\n# comment\n3 2\n255\n" + bytes(range(6)))
    c.add("p5_16bit.pgm", b"P5 2 1 65535 " + b"\xff\x00\x12\x34")
    c.add("p6.ppm", b"P6\n2 2\n255\n" + bytes(range(12)))
    c.add("p6_maxval_15.ppm", b"P6 1 1 15\n" + bytes([15, 7, 0]))
    c.add("p2.pgm", b"P2\n2 2\n10\n0 5\n10 3\n")
    c.add("p3.ppm", b"P3 1 2 255\n255 0 0\n0 255 0\n")
    c.add("p3_out_of_range.ppm", b"P3 1 1 255\n256 0 0\n")
    c.add("p6_truncated.ppm", b"P6\n4 4\n255\n" + bytes(10))
    c.add("p5_maxval_zero.pgm", b"P5 1 1 0\n\0")
    c.add("p5_huge.pgm", b"P5 99999999 99999999 255\n\0")
    c.add("pnm_negative.pgm", b"P5 -1 2 255\n\0\0")
    c.add("empty", b"")
    c.add("text", b"not an image")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    default = pathlib.Path(__file__).resolve().parent.parent / "build" / "bin" / "sparseview"
    ap.add_argument("--sparseview", default=str(default))
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        work = pathlib.Path(tmp)
        synth(args.sparseview, work / "scene")
        synth(args.sparseview, work / "vgg", "--vgg")
        scene_json(work / "scene")
        request_body(work / "scene")
        view_spec()
        scene_tar(work / "scene")
        vgg(work / "vgg")
        colmap()
        http_head()
        image(args.sparseview, work / "scene", work)
    for d in sorted(ROOT.iterdir()):
        files = list(d.iterdir())
        print(f"{d.name}: {len(files)} files, {sum(f.stat().st_size for f in files)} bytes")


if __name__ == "__main__":
    main()
