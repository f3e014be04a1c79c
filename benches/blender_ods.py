"""Blender Cycles' omnidirectional stereo of a cylstereo mesh, for `benches/e2e.rs`.

    blender -b --factory-startup -noaudio -P benches/blender_ods.py -- MESH.glb WIDTH HEIGHT IPD OUT_DIR

Imports the GLB (the mesh `stereo` writes), draws it unlit (its vertex colours, or its
base-colour texture, as emission: what cylstereo's renderer shows), and renders both eyes
with an equirectangular panoramic camera at the capture point with spherical stereo (Cycles'
ODS: the eye on a circle of radius IPD/2, pole merge from 60° to 75°, as cylstereo's default),
1 sample, no denoising, on the CPU with every core. Our camera frame is glTF's Y-up frame
turned so that Blender's camera looks along +Z of the photo (the panorama's centre column).

Prints `CYCLES_RENDER_S <seconds>` (both eyes, the render call alone: scene BVH build and
path tracing; the import is timed separately as `CYCLES_IMPORT_S`) and writes
`OUT_DIR/cycles_L.png` and `OUT_DIR/cycles_R.png`.
"""

import math
import os
import sys
import time

import bpy
import numpy

# Debian's Blender 3.4 glTF importer still uses `numpy.bool`, an alias NumPy 1.24 removed.
if "bool" not in numpy.__dict__:
    numpy.bool = bool


def main():
    argv = sys.argv[sys.argv.index("--") + 1:]
    mesh, width, height, ipd, out = argv[0], int(argv[1]), int(argv[2]), float(argv[3]), argv[4]
    bpy.ops.wm.read_factory_settings(use_empty=True)
    t = time.perf_counter()
    bpy.ops.import_scene.gltf(filepath=mesh)
    print(f"CYCLES_IMPORT_S {time.perf_counter() - t:.3f}")

    # Unlit: every material becomes an emission of its base-colour texture when it has one,
    # otherwise of the mesh's vertex colours (cylstereo's renderer draws colours unlit).
    for mat in bpy.data.materials:
        mat.use_nodes = True
        nodes, links = mat.node_tree.nodes, mat.node_tree.links
        image = next((n for n in nodes if n.type == "TEX_IMAGE"), None)
        for n in [n for n in nodes if n is not image]:
            nodes.remove(n)
        out_node = nodes.new("ShaderNodeOutputMaterial")
        emit = nodes.new("ShaderNodeEmission")
        if image is None:
            colour = nodes.new("ShaderNodeVertexColor")
            colour.layer_name = ""
            links.new(colour.outputs["Color"], emit.inputs["Color"])
        else:
            links.new(image.outputs["Color"], emit.inputs["Color"])
        links.new(emit.outputs["Emission"], out_node.inputs["Surface"])

    scene = bpy.context.scene
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = 1
    scene.cycles.use_denoising = False
    scene.cycles.use_adaptive_sampling = False
    scene.cycles.max_bounces = 0
    scene.render.threads_mode = "AUTO"
    scene.render.resolution_x = width
    scene.render.resolution_y = height
    scene.render.resolution_percentage = 100
    scene.render.film_transparent = False
    scene.view_settings.view_transform = "Standard"
    scene.world = bpy.data.worlds.new("black")
    scene.render.use_multiview = True
    scene.render.views_format = "STEREO_3D"
    scene.render.image_settings.views_format = "INDIVIDUAL"
    scene.render.image_settings.file_format = "PNG"

    cam_data = bpy.data.cameras.new("ods")
    cam_data.type = "PANO"
    # Blender 3.x keeps the panorama type on the Cycles camera settings, 4.x on the camera.
    if hasattr(cam_data, "panorama_type"):
        cam_data.panorama_type = "EQUIRECTANGULAR"
    else:
        cam_data.cycles.panorama_type = "EQUIRECTANGULAR"
    cam_data.stereo.interocular_distance = ipd
    cam_data.stereo.convergence_mode = "PARALLEL"
    cam_data.stereo.use_spherical_stereo = True
    cam_data.stereo.use_pole_merge = True
    cam_data.stereo.pole_merge_angle_from = math.radians(60.0)
    cam_data.stereo.pole_merge_angle_to = math.radians(75.0)
    cam = bpy.data.objects.new("ods", cam_data)
    scene.collection.objects.link(cam)
    # The importer turns glTF's Y-up into Blender's Z-up; the photo's forward (glTF −Z... our +Z
    # is glTF's −Z) becomes Blender's +Y. Blender's equirectangular camera looks along its
    # local −Z with +Y up: rotate it to look along +Y with +Z up.
    cam.location = (0.0, 0.0, 0.0)
    cam.rotation_euler = (math.radians(90.0), 0.0, 0.0)
    scene.camera = cam

    scene.render.filepath = os.path.join(out, "cycles_")
    t = time.perf_counter()
    bpy.ops.render.render(write_still=True)
    print(f"CYCLES_RENDER_S {time.perf_counter() - t:.3f}")


main()
