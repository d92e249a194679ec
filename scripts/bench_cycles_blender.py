# Run by scripts/bench-cycles inside Blender 3.4 (Debian's blender uses the system python,
# so h5py and numpy import):
#   blender -b --factory-startup --python scripts/bench_cycles_blender.py -- \
#       --scene SCENE.h5 --mesh-root DIR --out DIR [--views N] [--samples 16,64,128,256]
#       [--reference 1024] [--threads 2] [--ours-ms MS]
# Rebuilds a bingrasp scene file's objects, bin and table in Blender and renders its views
# with Cycles on the CPU:
#  1. Z pass semantics and camera conventions on an analytic tilted plane;
#  2. per view, a depth-only frame (1 sample at each pixel centre) compared with the file's
#     depth_gt (and instance ids with the object index pass);
#  3. on view 0, RGB at each --samples count against a --reference count picks the lowest
#     "clean" count (RMSE <= --clean-rmse 8-bit sRGB levels); a single --samples value
#     skips the search; the other views are then timed at that count.
# Prints "bench-cycles:" lines, writes OUT/cycles_result.json; exits 1 if a check fails.
# Conventions (/work/shared/DESIGN.md): SI units, world z up, camera OpenCV (x right, y down,
# z forward), pixel u covers [u - 1/2, u + 1/2], depth = z along the optical axis.
import argparse
import json
import os
import re
import sys
import time

import bpy
import h5py
import numpy as np
from mathutils import Matrix

CV_TO_BLENDER_CAM = np.diag([1.0, -1.0, -1.0, 1.0])  # Blender cameras look down -z, y up
MISS_M = 1e9  # Cycles writes 1e10 where a camera ray hits nothing
BOUNCES = 3  # BlenderProc's default light paths (DefaultConfig: max 3, glossy 0, ...)


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    p = argparse.ArgumentParser(prog="bench_cycles_blender.py")
    p.add_argument("--scene", required=True)
    p.add_argument("--mesh-root", required=True, help="folder the scene's mesh_path is relative to")
    p.add_argument("--out", required=True, help="folder for images and cycles_result.json")
    p.add_argument("--views", type=int, default=2)
    p.add_argument("--samples", default="16,64,128,256")
    p.add_argument("--reference", type=int, default=1024, help="samples of the reference image")
    p.add_argument("--clean-rmse", type=float, default=2.0,
                   help="clean: RMSE vs the reference at most this, in 8-bit sRGB levels")
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--tolerance-m", type=float, default=0.001)
    p.add_argument("--ours-ms", type=float, default=0.0, help="our full render per view")
    return p.parse_args(argv)


def say(*a):
    print("bench-cycles:", *a, flush=True)


# ---------------------------------------------------------------- scene set-up

def reset_scene(threads, data_dir):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.engine = "CYCLES"
    c = scene.cycles
    c.device = "CPU"
    c.use_adaptive_sampling = False  # a fixed sample count: times are per known count
    c.use_denoising = False  # Debian's build has no OpenImageDenoise (nor OptiX)
    c.max_bounces, c.diffuse_bounces, c.glossy_bounces = BOUNCES, 3, 0
    c.transmission_bounces, c.transparent_max_bounces, c.volume_bounces = 0, 8, 0
    scene.render.threads_mode = "FIXED"
    scene.render.threads = threads
    scene.render.use_persistent_data = True  # keep the synced scene and BVH between frames
    scene.render.resolution_percentage = 100
    scene.render.pixel_aspect_x = scene.render.pixel_aspect_y = 1.0
    scene.render.image_settings.file_format = "PNG"
    scene.render.image_settings.color_mode = "RGB"
    scene.view_settings.view_transform = "Standard"  # plain sRGB, like our rgb
    scene.world = bpy.data.worlds.new("world")
    scene.view_layers[0].use_pass_z = True
    scene.view_layers[0].use_pass_object_index = True
    # Compositor: the picture goes to the render result, (depth, object index) to a float
    # EXR that we read back (the Viewer image stays empty in background mode).
    scene.use_nodes = True
    tree = scene.node_tree
    tree.nodes.clear()
    layers = tree.nodes.new("CompositorNodeRLayers")
    composite = tree.nodes.new("CompositorNodeComposite")
    combine = tree.nodes.new("CompositorNodeCombineColor")
    exr = tree.nodes.new("CompositorNodeOutputFile")
    exr.base_path = data_dir
    exr.format.file_format = "OPEN_EXR"
    exr.format.color_depth = "32"
    exr.format.exr_codec = "NONE"
    exr.format.color_mode = "RGB"
    exr.file_slots[0].path = "data"
    tree.links.new(layers.outputs["Image"], composite.inputs["Image"])
    tree.links.new(layers.outputs["Depth"], combine.inputs[0])
    tree.links.new(layers.outputs["IndexOB"], combine.inputs[1])
    tree.links.new(combine.outputs[0], exr.inputs[0])
    return scene


def set_camera(scene, K, world_from_cam, width, height):
    fx, fy, cx, cy = K[0, 0], K[1, 1], K[0, 2], K[1, 2]
    if abs(fx - fy) > 1e-9 * fx or K[0, 1] != 0:
        raise SystemExit("bench-cycles: fx != fy or a skewed K: no Blender camera matches it")
    cam = scene.camera
    if cam is None:
        cam = bpy.data.objects.new("camera", bpy.data.cameras.new("camera"))
        scene.collection.objects.link(cam)
        scene.camera = cam
    scene.render.resolution_x, scene.render.resolution_y = width, height
    d = cam.data
    d.sensor_fit = "HORIZONTAL"  # lens and shifts in units of the image width
    d.sensor_width = 36.0
    d.lens = fx * d.sensor_width / width
    # Blender's frame centre is the OpenCV pixel ((W - 1) / 2, (H - 1) / 2); a shift moves
    # the frame (+x right, +y up) away from the optical axis.
    d.shift_x = ((width - 1) / 2.0 - cx) / width
    d.shift_y = (cy - (height - 1) / 2.0) / width
    d.clip_start, d.clip_end = 0.01, 100.0
    cam.matrix_world = Matrix((world_from_cam @ CV_TO_BLENDER_CAM).tolist())


def material(name, srgb, metallic=0.0, transmission=0.0, roughness=0.5):
    m = bpy.data.materials.new(name)
    m.use_nodes = True
    bsdf = m.node_tree.nodes["Principled BSDF"]
    lin = [c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4 for c in srgb]
    bsdf.inputs["Base Color"].default_value = (*lin, 1.0)
    bsdf.inputs["Metallic"].default_value = metallic
    bsdf.inputs["Transmission"].default_value = transmission
    bsdf.inputs["Roughness"].default_value = roughness
    return m


def mesh_object(name, verts, faces, world_from_local, mat):
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(verts, [], faces)
    mesh.materials.append(mat)
    obj = bpy.data.objects.new(name, mesh)
    obj.matrix_world = Matrix(np.asarray(world_from_local).tolist())
    bpy.context.scene.collection.objects.link(obj)
    return obj


def box_object(name, lo, hi, world_from_bin, mat):
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    verts = [(x, y, z) for x in (x0, x1) for y in (y0, y1) for z in (z0, z1)]
    faces = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    return mesh_object(name, verts, faces, world_from_bin, mat)


def import_mesh(path):
    """Imports a mesh file in its own coordinates (no axis conversion) as one mesh."""
    before = set(bpy.data.objects)
    ext = os.path.splitext(path)[1].lower()
    if ext == ".obj":
        bpy.ops.wm.obj_import(filepath=path, forward_axis="Y", up_axis="Z")
    elif ext == ".stl":
        bpy.ops.wm.stl_import(filepath=path, forward_axis="Y", up_axis="Z")
    elif ext == ".ply":
        bpy.ops.import_mesh.ply(filepath=path)  # no axis conversion in this importer
    else:  # glTF's importer turns y up into z up; not undone here yet
        raise SystemExit(f"bench-cycles: no importer set up for {path}")
    new = [o for o in bpy.data.objects if o not in before and o.type == "MESH"]
    if not new:
        raise SystemExit(f"bench-cycles: {path}: the importer made no mesh")
    for o in new:  # bake any importer transform into the vertices
        o.data.transform(o.matrix_world)
        o.matrix_world = Matrix.Identity(4)
    if len(new) > 1:
        with bpy.context.temp_override(active_object=new[0], selected_editable_objects=new):
            bpy.ops.object.join()
    mesh = new[0].data
    bpy.data.objects.remove(new[0])
    return mesh


def build_scene(f, mesh_root):
    """Objects (mesh file x scale, then world_from_object), the bin as five boxes and the
    table plane exactly as geometry/scene_geometry.cpp builds them, one area light."""
    objs = f["objects"]
    names = [n.decode() for n in objs["name"][()]]
    paths = [p.decode() for p in objs["mesh_path"][()]]
    kinds, scales, poses = objs["material"][()], objs["scale"][()], objs["world_from_object"][()]
    meshes = {}
    for i, (name, path) in enumerate(zip(names, paths)):
        if path not in meshes:
            mesh = meshes[path] = import_mesh(os.path.join(mesh_root, path))
            mesh.materials.clear()
            if kinds[i] == 1:  # metallic
                mesh.materials.append(material(name, (0.8, 0.8, 0.82), metallic=1.0,
                                               roughness=0.2))
            elif kinds[i] == 2:  # transparent
                mesh.materials.append(material(name, (0.9, 0.95, 0.97), transmission=1.0,
                                               roughness=0.0))
            else:
                mesh.materials.append(material(name, (0.8, 0.3 + 0.1 * (i % 5), 0.2)))
        obj = bpy.data.objects.new(f"{i + 1}_{name}", meshes[path])
        obj.matrix_world = Matrix((poses[i] @ np.diag([scales[i]] * 3 + [1.0])).tolist())
        obj.pass_index = i + 1  # our instance id
        bpy.context.scene.collection.objects.link(obj)
    b = f["bin"]
    sx, sy, h = b["inner_size"][()] * [0.5, 0.5, 1.0]
    t = float(b["wall_thickness"][()])
    w = b["world_from_bin"][()]
    bin_mat = material("bin", (0.25, 0.35, 0.55))
    box_object("floor", (-sx - t, -sy - t, -t), (sx + t, sy + t, 0), w, bin_mat)
    box_object("wall+x", (sx, -sy - t, 0), (sx + t, sy + t, h), w, bin_mat)
    box_object("wall-x", (-sx - t, -sy - t, 0), (-sx, sy + t, h), w, bin_mat)
    box_object("wall+y", (-sx, sy, 0), (sx, sy + t, h), w, bin_mat)
    box_object("wall-y", (-sx, -sy - t, 0), (sx, -sy, h), w, bin_mat)
    s = 2.0  # table half size, as TableMesh
    mesh_object("table", [(-s, -s, -t), (s, -s, -t), (s, s, -t), (-s, s, -t)], [(0, 1, 2, 3)], w,
                material("table", (0.6, 0.55, 0.45)))
    light = bpy.data.lights.new("key", "AREA")
    light.shape, light.size, light.energy = "DISK", 0.4, 40.0  # W: few clipped pixels
    lamp = bpy.data.objects.new("key", light)
    lamp.location = (0.3, -0.2, 1.5)
    bpy.context.scene.collection.objects.link(lamp)
    bpy.context.scene.world.color = (0.05, 0.05, 0.05)  # dim ambient
    return len(names), sum(len(m.polygons) for m in meshes.values())


# ---------------------------------------------------------------- rendering

def timed_render():
    """bpy.ops.render.render(); returns (wall ms, CPU ms of all of Blender's threads)."""
    t0, c0 = time.perf_counter(), time.process_time()
    bpy.ops.render.render()
    return (time.perf_counter() - t0) * 1e3, (time.process_time() - c0) * 1e3


def render(scene, data_dir, samples, bounces=BOUNCES, filter_px=1.5, png=""):
    """One frame. Returns ([(wall, CPU) ms of the render call, and for 1-sample frames of
    the same call again without the compositor (which writes the EXR)], depth, object
    index)."""
    c = scene.cycles
    c.samples, c.max_bounces, c.filter_width = samples, bounces, filter_px
    times = [timed_render()]
    if samples == 1:
        scene.render.use_compositing = False
        times.append(timed_render())
        scene.render.use_compositing = True
    if png:
        bpy.data.images["Render Result"].save_render(png)
    img = bpy.data.images.load(os.path.join(data_dir, f"data{scene.frame_current:04d}.exr"))
    img.colorspace_settings.name = "Non-Color"
    w, h = img.size
    px = np.empty(w * h * img.channels, np.float32)
    img.pixels.foreach_get(px)
    px = px.reshape(h, w, img.channels)[::-1]  # Blender images start at the bottom row
    bpy.data.images.remove(img)
    return times, px[..., 0].copy(), np.rint(px[..., 1]).astype(np.int32)


def depth_only(scene, data_dir):
    """Each pixel sampled once at its centre (filter 0.01 px), camera rays only."""
    return render(scene, data_dir, 1, bounces=0, filter_px=0.01)


def load_png(path):
    img = bpy.data.images.load(path)
    w, h = img.size
    px = np.empty(w * h * img.channels, np.float32)
    img.pixels.foreach_get(px)
    bpy.data.images.remove(img)
    return np.rint(px.reshape(h, w, -1)[::-1, :, :3] * 255.0)


def check_plane(scene, data_dir, K, width, height):
    """Z pass semantics and pixel convention: a plane tilted by ~36 deg through 0.5 m on the
    axis, camera at the origin; Cycles' depth against planar z and against ray length."""
    set_camera(scene, K, np.eye(4), width, height)
    n = np.array([0.6, -0.4, -1.0]) / np.linalg.norm([0.6, -0.4, -1.0])
    p0 = np.array([0.0, 0.0, 0.5])
    a = np.cross(n, [1.0, 0, 0])
    a /= np.linalg.norm(a)
    b = np.cross(n, a)
    quad = [tuple(p0 + 3 * (sa * a + sb * b)) for sa, sb in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
    obj = mesh_object("plane", quad, [(0, 1, 2, 3)], np.eye(4), material("plane", (0.5,) * 3))
    z = depth_only(scene, data_dir)[1]
    bpy.data.objects.remove(obj)
    u, v = np.meshgrid(np.arange(width), np.arange(height))
    rays = np.stack([(u - K[0, 2]) / K[0, 0], (v - K[1, 2]) / K[1, 1], np.ones(u.shape)], -1)
    planar = (n @ p0) / (rays @ n)  # rays have z = 1, so the ray parameter is planar z
    err_z = np.abs(z - planar).max()
    err_len = np.abs(z - planar * np.linalg.norm(rays, axis=-1)).max()
    half_px = 0.5 * np.hypot(*np.gradient(planar)).mean()  # what half a pixel would cost
    return err_z, err_len, half_px


# ---------------------------------------------------------------- main

def compare_depth(v, z, index, tol):
    ours = v["depth_gt"][()]
    ours_ok, theirs_ok = ours > 0, z < MISS_M
    both = ours_ok & theirs_ok
    diff = np.abs(z - ours)
    agree = both & (diff <= tol)
    inst = v["instance"][()].astype(np.int32) == np.where(theirs_ok, index, 0)
    sensor = v["depth"][()]
    s_ok = both & (sensor > 0)
    s_agree = s_ok & (np.abs(z - sensor) <= tol)
    return dict(both=int(both.sum()), agree=int(agree.sum()), pixels=ours.size,
                validity=int((ours_ok != theirs_ok).sum()), instance=int(inst.sum()),
                max_mm=float(diff[both].max() * 1e3), median_mm=float(np.median(diff[both]) * 1e3),
                sensor_pct=float(s_agree.sum() / max(1, s_ok.sum()) * 100))


def main():
    args = parse_args()
    levels = sorted(int(s) for s in args.samples.split(","))
    os.makedirs(args.out, exist_ok=True)
    data_dir = os.path.join(args.out, "cycles_data")
    f = h5py.File(args.scene, "r")
    views = sorted(f["views"].keys())[:args.views]
    height, width = f["views"][views[0]]["depth_gt"].shape
    failed = []

    # 1. Conventions, on the file's K and on one with the principal point moved off centre.
    scene = reset_scene(args.threads, data_dir)
    K = f["views"][views[0]]["K"][()]
    K_off = K.copy()
    K_off[0, 2] += 37.3
    K_off[1, 2] -= 21.7
    for label, k in (("file's K", K), ("cx +37.3, cy -21.7 px", K_off)):
        ez, elen, half_px = check_plane(scene, data_dir, k, width, height)
        semantics = "planar z" if ez < 1e-5 else ("ray length" if elen < 1e-5 else "neither")
        say(f"Z pass on a tilted plane ({label}, every pixel): max error {ez * 1e3:.4f} mm "
            f"as planar z, {elen * 1e3:.1f} mm as ray length -> {semantics} (half a pixel "
            f"off would err {half_px * 1e3:.2f} mm)")
        if semantics != "planar z":
            failed.append(f"Z pass / camera convention on the plane ({label}): {semantics}")

    scene = reset_scene(args.threads, data_dir)
    t0 = time.perf_counter()
    n_obj, n_poly = build_scene(f, args.mesh_root)
    import_ms = (time.perf_counter() - t0) * 1e3
    say(f"scene {os.path.basename(args.scene)}: {n_obj} objects ({n_poly} polygons), bin, "
        f"table, {width}x{height}, Cycles CPU {args.threads} threads, light paths max "
        f"{BOUNCES} bounces (BlenderProc's defaults), adaptive sampling and denoising off; "
        f"mesh import + set-up {import_ms:.0f} ms")

    # 2. Depth-only frames. The first render also syncs the scene and builds the BVH;
    # persistent data keeps both for the later frames (only the camera moves). Timed:
    # each frame's render call again without the compositor (which writes the EXR).
    depth_ms, total = [], {}
    for k, name in enumerate(views):
        v = f["views"][name]
        set_camera(scene, v["K"][()], v["world_from_cam"][()], width, height)
        times, z, index = depth_only(scene, data_dir)
        if k == 0:
            first_ms = times[0][0]
        depth_ms.append(times[-1])
        r = compare_depth(v, z, index, args.tolerance_m)
        say(f"  view {name} depth_gt vs Cycles: {r['agree'] / r['both'] * 100:.3f} % of "
            f"{r['both']} pixels with both valid within {args.tolerance_m * 1e3:g} mm "
            f"({r['both'] - r['agree']} outside; max {r['max_mm']:.1f} mm, median "
            f"{r['median_mm']:.4f} mm); validity differs on {r['validity']} px; instance ids "
            f"agree on {r['instance'] / r['pixels'] * 100:.3f} %; sensor `depth` within "
            f"{args.tolerance_m * 1e3:g} mm on {r['sensor_pct']:.1f} %; "
            f"{times[-1][0]:.0f} ms ({times[-1][1]:.0f} ms CPU)")
        for key in ("both", "agree", "pixels", "validity", "instance"):
            total[key] = total.get(key, 0) + r[key]
        np.save(os.path.join(args.out, f"cycles_depth_{name}.npy"), z)
    agree_pct = total["agree"] / total["both"] * 100
    validity_pct = total["validity"] / total["pixels"] * 100
    if agree_pct < 99.9:
        failed.append(f"depth agreement {agree_pct:.3f} % < 99.9 %")

    # 3. Sample count on view 0, then that count on the other views.
    v = f["views"][views[0]]
    set_camera(scene, v["K"][()], v["world_from_cam"][()], width, height)
    sweep, clean, rgb_ms, rest = {}, levels[-1], [], views
    how = "as given"
    if len(levels) > 1:
        ref_png = os.path.join(args.out, f"cycles_rgb_{views[0]}_{args.reference}spp.png")
        wall, cpu = render(scene, data_dir, args.reference, png=ref_png)[0][0]
        ref = load_png(ref_png)
        say(f"  view {views[0]} RGB, reference {args.reference} samples: {wall:.0f} ms "
            f"({cpu:.0f} ms CPU), mean {ref.mean():.0f} of 255, "
            f"{(ref.max(-1) >= 255).mean() * 100:.1f} % of pixels clipped (would hide noise)")
        clean = None
        for s in levels:
            png = os.path.join(args.out, f"cycles_rgb_{views[0]}_{s}spp.png")
            wall, cpu = render(scene, data_dir, s, png=png)[0][0]
            rmse = float(np.sqrt(((load_png(png) - ref) ** 2).mean()))
            sweep[s] = dict(ms=wall, cpu_ms=cpu, rmse=rmse)
            say(f"  view {views[0]} RGB, {s:4d} samples: {wall:7.0f} ms/frame ({cpu:.0f} ms "
                f"CPU), RMSE vs {args.reference} samples {rmse:.2f} levels of 255")
            if clean is None and rmse <= args.clean_rmse:
                clean = s
        how = f"the lowest with RMSE <= {args.clean_rmse} levels vs {args.reference}"
        if clean is None:
            clean = levels[-1]
            how = f"none reached RMSE <= {args.clean_rmse}: the highest"
        rgb_ms, rest = [(sweep[clean]["ms"], sweep[clean]["cpu_ms"])], views[1:]
    for name in rest:
        v = f["views"][name]
        set_camera(scene, v["K"][()], v["world_from_cam"][()], width, height)
        png = os.path.join(args.out, f"cycles_rgb_{name}_{clean}spp.png")
        rgb_ms.append(render(scene, data_dir, clean, png=png)[0][0])
    (clean_ms, clean_cpu), (d_ms, d_cpu) = np.median(rgb_ms, 0), np.median(depth_ms, 0)
    say(f"Cycles RGB at {clean} samples ({how}): {clean_ms:.0f} ms/frame, {clean_cpu:.0f} ms "
        f"CPU (median of {len(rgb_ms)} view(s), scene already synced)")
    say(f"Cycles depth only (1 sample at the pixel centre, no bounces): {d_ms:.0f} ms/frame, "
        f"{d_cpu:.0f} ms CPU (median of {len(views)}, synced); first frame {first_ms:.0f} ms "
        f"with scene sync, BVH and the compositor; mesh import + set-up {import_ms:.0f} ms")
    say(f"depth agreement with our depth_gt ({len(views)} view(s)): {agree_pct:.3f} % of "
        f"pixels with both valid within {args.tolerance_m * 1e3:g} mm (target >= 99.9 %), "
        f"validity differs on {validity_pct:.3f} %, instance ids agree on "
        f"{total['instance'] / total['pixels'] * 100:.3f} %")
    if args.ours_ms > 0:
        # Ours busy on all its threads for its whole wall time bounds its CPU time above.
        ours_cpu = args.ours_ms * args.threads
        say(f"Cycles / ours ({args.ours_ms:.1f} ms/view, wall): RGB at {clean} samples "
            f"{clean_ms / args.ours_ms:.0f}x, depth only {d_ms / args.ours_ms:.1f}x; in CPU "
            f"time (ours <= {ours_cpu:.0f} ms: {args.threads} threads busy) >= "
            f"{clean_cpu / ours_cpu:.0f}x and >= {d_cpu / ours_cpu:.1f}x")
    result = dict(clean_samples=clean, clean_ms=clean_ms, clean_cpu_ms=clean_cpu,
                  depth_only_ms=d_ms, depth_only_cpu_ms=d_cpu,
                  first_frame_ms=first_ms, import_ms=import_ms, sweep=sweep,
                  reference_samples=args.reference, agree_pct=agree_pct,
                  validity_differs_pct=validity_pct, ours_ms=args.ours_ms, failed=failed)
    with open(os.path.join(args.out, "cycles_result.json"), "w") as fp:
        json.dump(result, fp, indent=1)
    for msg in failed:
        say("FAILED:", msg)
    sys.stdout.flush()
    os._exit(1 if failed else 0)


try:
    main()
except BaseException:  # blender -b would exit 0 after a Python error
    import traceback
    traceback.print_exc()
    sys.stdout.flush()
    os._exit(1)
