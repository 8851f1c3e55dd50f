"""Development tools, not shipped with the add-on or the library: the labelled reference-video
renderer (``tools.render``), the demo's Blender scene (``tools.demo_scene``) and the demo driver
(``python -m tools.demo``, run from the repository root; ``scripts/demo.sh``)."""
