"""Registration and the sidebar: what the user sees exists and hands over the right settings.

Panels cannot be drawn without a window, so their ``draw`` runs against a recording layout that
checks every property it is asked to show exists and every icon is one Blender knows.
"""

from __future__ import annotations

from types import SimpleNamespace

import pytest

pytestmark = pytest.mark.blender


class Recorder:
    """A stand-in for ``bpy.types.UILayout`` that checks and records calls."""

    def __init__(self, icons, log):
        self.icons, self.log = icons, log
        self.use_property_split = self.use_property_decorate = False

    def column(self, **kwargs):
        return Recorder(self.icons, self.log)

    row = column

    def prop(self, data, name, **kwargs):
        assert name in data.bl_rna.properties.keys(), name
        self.log.append(("prop", name))

    def label(self, text="", icon="NONE"):
        assert icon in self.icons
        self.log.append(("label", text))

    def operator(self, idname, text="", icon="NONE"):
        assert icon in self.icons, icon
        import bpy

        module, name = idname.split(".")
        assert hasattr(getattr(bpy.ops, module), name), idname
        props = SimpleNamespace()
        self.log.append(("operator", idname, props))
        return props


def draw(bpy, panel, context):
    icons = bpy.types.UILayout.bl_rna.functions["prop"].parameters["icon"].enum_items.keys()
    log = []
    panel.draw(SimpleNamespace(layout=Recorder(set(icons), log)), context)
    return log


def test_classes_operators_and_menu_are_registered(blank, addon):
    bpy = blank
    for name in (
        "AUGMG_OT_import_mocap",
        "AUGMG_OT_apply_mocap",
        "AUGMG_OT_export_bvh",
        "AUGMG_PT_import_mocap",
        "AUGMG_PT_armature_motion",
    ):
        assert hasattr(bpy.types, name), name
    assert addon.mocap.props.AUGMG_PG_import_settings.is_registered
    assert isinstance(bpy.context.scene.augmg_import, addon.mocap.props.AUGMG_PG_import_settings)
    op = bpy.types.AUGMG_OT_import_mocap
    assert op.bl_options == {"REGISTER", "UNDO", "PRESET"}
    rna = bpy.ops.augmg.import_mocap.get_rna_type()
    assert rna.properties["filter_glob"].default == "*.bvh"
    assert "OFFSET" in rna.description  # the root-offset convention is documented
    for panel in (bpy.types.AUGMG_PT_import_mocap, bpy.types.AUGMG_PT_armature_motion):
        assert (panel.bl_space_type, panel.bl_region_type, panel.bl_category) == (
            "VIEW_3D",
            "UI",
            "AugMG",
        )
    assert bpy.types.AUGMG_PT_import_mocap.bl_label == "Import Mocap"
    assert addon.mocap.ops.menu_import in bpy.types.TOPBAR_MT_file_import._dyn_ui_initialize()
    assert not bpy.ops.augmg.export_bvh.poll()  # no armature: nothing to export
    assert not bpy.ops.augmg.apply_mocap.poll()


def test_import_panel_hands_its_settings_to_the_operator(blank, addon):
    bpy = blank
    settings = bpy.context.scene.augmg_import
    settings.global_scale = 0.01
    settings.frame_start = 7
    settings.use_fps_scale = True
    settings.rotation_mode = "XYZ"
    settings.axis_up = "Z"
    settings.axis_forward = "Y"
    log = draw(bpy, bpy.types.AUGMG_PT_import_mocap, bpy.context)
    ops = [entry for entry in log if entry[0] == "operator"]
    assert len(ops) == 1 and ops[0][1] == "augmg.import_mocap"
    handed = vars(ops[0][2])
    assert set(handed) == set(addon.mocap.props.IMPORT_SETTINGS)
    assert set(handed) <= set(bpy.ops.augmg.import_mocap.get_rna_type().properties.keys())
    assert handed["global_scale"] == pytest.approx(0.01)
    assert (handed["frame_start"], handed["use_fps_scale"], handed["rotation_mode"]) == (
        7,
        True,
        "XYZ",
    )
    assert (handed["axis_forward"], handed["axis_up"]) == ("Y", "Z")
    shown = {entry[1] for entry in log if entry[0] == "prop"}
    assert shown == set(addon.mocap.props.IMPORT_SETTINGS)


def test_armature_panel_shows_for_armatures_only(blank, addon, data_dir):
    bpy = blank
    panel = bpy.types.AUGMG_PT_armature_motion
    assert not panel.poll(bpy.context)
    path = data_dir / "mocap/deepmimic/bvh/humanoid3d_jump.bvh"
    assert bpy.ops.augmg.import_mocap(filepath=str(path)) == {"FINISHED"}
    assert panel.poll(bpy.context)
    log = draw(bpy, panel, bpy.context)
    assert ("label", "Action: humanoid3d_jump") in log
    assert [e[1] for e in log if e[0] == "operator"] == ["augmg.apply_mocap", "augmg.export_bvh"]
    assert bpy.ops.augmg.export_bvh.poll() and bpy.ops.augmg.apply_mocap.poll()
