"""A recording stand-in for ``bpy.types.UILayout``: panels cannot draw without a window, so
the add-on tests draw them into this, which checks every property, icon, operator and list
against Blender's own RNA and records what was drawn."""

from __future__ import annotations

from types import SimpleNamespace


def icons(bpy) -> set[str]:
    """Every icon name Blender knows."""
    return set(bpy.types.UILayout.bl_rna.functions["prop"].parameters["icon"].enum_items.keys())


class Recorder:
    """Checks and records what a panel draws into ``log``."""

    def __init__(self, icons, log):
        self.icons, self.log = icons, log
        self.use_property_split = self.use_property_decorate = self.alert = False
        self.alignment = "EXPAND"

    def _child(self, *args, **kwargs):
        return Recorder(self.icons, self.log)

    column = row = box = split = _child

    def separator(self, **kwargs):
        self.log.append(("separator",))

    def prop(self, data, name, text=None, icon="NONE", **kwargs):
        assert name in data.bl_rna.properties.keys(), name
        assert icon in self.icons, icon
        self.log.append(("prop", name))

    def prop_search(self, data, name, search_data, search_name, text=None, icon="NONE", **kw):
        assert name in data.bl_rna.properties.keys(), name
        assert search_name in search_data.bl_rna.properties.keys(), search_name
        assert icon in self.icons, icon
        self.log.append(("prop_search", name, search_name))

    def label(self, text="", icon="NONE"):
        assert icon in self.icons, icon
        self.log.append(("label", text))

    def operator(self, idname, text="", icon="NONE"):
        assert icon in self.icons, icon
        import bpy

        module, name = idname.split(".")
        assert hasattr(getattr(bpy.ops, module), name), idname
        props = SimpleNamespace()
        self.log.append(("operator", idname, props))
        return props

    def template_list(self, listtype, list_id, data, prop, active_data, active_prop, **kw):
        import bpy

        assert hasattr(bpy.types, listtype), listtype
        assert (
            prop in data.bl_rna.properties.keys()
            and active_prop in active_data.bl_rna.properties.keys()
        )
        self.log.append(("list", listtype, prop))

    def template_icon(self, icon_value=0, scale=1.0):
        self.log.append(("icon", icon_value, scale))

    def icon(self, data):
        self.log.append(("icon_of", data.name))
        return 0

    def progress(self, factor=0.0, type="BAR", text=""):
        assert 0.0 <= factor <= 1.0
        self.log.append(("progress", factor, text))


def draw(bpy, panel, context):
    """What ``panel`` draws in ``context``, as the recorded log."""
    log = []
    panel.draw(SimpleNamespace(layout=Recorder(icons(bpy), log)), context)
    return log


def operators_in(log):
    return [e[1] for e in log if e[0] == "operator"]


def labels_in(log):
    return [e[1] for e in log if e[0] == "label"]
