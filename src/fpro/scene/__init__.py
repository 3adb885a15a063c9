"""Engine layout scenes: obstacles, ports, pipe tasks and the signed-distance collision field.

>>> from fpro.scene import load_scene, load_field
>>> scene = load_scene("simple")
>>> field = load_field(scene)                      # built once, then cached on disk
>>> task = scene.tasks["S-1"]
>>> bool(field.collides(task.start.position[None], task.radius)[0])
False
"""

from fpro.scene.field import CollisionField, default_ray_directions, load_field
from fpro.scene.loader import PipeTask, Port, Scene, builtin_names, load_scene, scene_from_dict

__all__ = [
    "CollisionField",
    "PipeTask",
    "Port",
    "Scene",
    "builtin_names",
    "default_ray_directions",
    "load_field",
    "load_scene",
    "scene_from_dict",
]
