"""What the sidebar's panels share: their place, progress bars, option columns and list
buttons."""

import os

from .jobs import fail


class SidebarPanel:
    """Mixin of a panel in the 3D viewport's sidebar (N panel) tab "AugMG"."""

    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "AugMG"


def draw_progress(layout, job, cancel_idname, text=None):
    """The job's progress bar (``text``: default title and percentage) and a Cancel button."""
    row = layout.row(align=True)
    if text is None:
        text = f"{job.title} {100 * job.fraction:.0f}%"
    row.progress(factor=job.fraction, type="BAR", text=text)
    row.operator(cancel_idname, text="", icon="CANCEL")


def draw_columns(layout, settings, *groups, heading="Animation"):
    """The properties of ``settings`` named by ``groups`` (tuples of names), one column per
    group; columns after the first get ``heading``."""
    for k, names in enumerate(groups):
        col = layout.column(heading=heading) if k else layout.column()
        for name in names:
            col.prop(settings, name)


class RemoveActiveOperator:
    """Mixin of an operator removing the active item of a list property of the scene's
    settings and keeping the index inside the list. Subclasses set ``settings`` (the scene's
    property group attribute), ``items`` and ``index`` (its list and index properties) and
    ``what`` (an item's name in messages)."""

    bl_options = {"REGISTER", "UNDO"}

    settings = items = index = what = ""

    @classmethod
    def poll(cls, context):
        settings = getattr(context.scene, cls.settings)
        return 0 <= getattr(settings, cls.index) < len(getattr(settings, cls.items))

    def execute(self, context):
        if not self.poll(context):
            return fail(self, f"no {self.what} is selected")
        settings = getattr(context.scene, self.settings)
        collection = getattr(settings, self.items)
        collection.remove(getattr(settings, self.index))
        setattr(settings, self.index, min(getattr(settings, self.index), len(collection) - 1))
        return {"FINISHED"}


def chosen_paths(op):
    """The paths a file browser operator was given (its ``files`` in ``directory``, else its
    ``filepath``); [] when there are none."""
    names = [f.name for f in op.files if f.name]
    if names:
        return [os.path.join(op.directory, n) for n in names]
    return [op.filepath] if op.filepath else []


def require(cls, *conditions):
    """An operator's ``poll``: True when every (holds, message) of ``conditions`` holds, else
    False with the first failing one's message under its button."""
    for holds, message in conditions:
        if not holds:
            cls.poll_message_set(message)
            return False
    return True


#: The poll messages several sections' operators share.
NEED_ARMATURE = "Make an armature active"
NEED_GRAPH = "Build or load a motion graph first"


def draw_target_hint(layout, context):
    """Say to make an armature active when the active object is none."""
    obj = context.active_object
    if obj is None or obj.type != "ARMATURE":
        layout.label(text="Make the target armature active", icon="INFO")


def draw_grid_item(ui_list, layout, icon):
    """A UIList item in the grid layout (its ``icon`` alone): True when ``ui_list`` shows the
    grid layout and the item is drawn, else False (the caller draws its row)."""
    if ui_list.layout_type != "GRID":
        return False
    layout.alignment = "CENTER"
    layout.label(text="", icon=icon)
    return True


def split_properties(layout):
    """Lay properties out as label and value columns, without animation decorators."""
    layout.use_property_split = True
    layout.use_property_decorate = False


def draw_save_load(layout, save_idname, load_idname, noun):
    """Save and Load buttons side by side ("Save <noun>", "Load <noun>")."""
    row = layout.row(align=True)
    row.operator(save_idname, text=f"Save {noun}", icon="EXPORT")
    row.operator(load_idname, text=f"Load {noun}", icon="IMPORT")
