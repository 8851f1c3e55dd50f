"""What the sidebar's panels share: the panels themselves (:func:`sidebar_panel`), progress
bars, option columns, UI lists and their buttons."""

import os

import bpy

from .jobs import fail


def sidebar_panel(idname, label, draw, parent=None, options=None, poll=None, space="VIEW_3D"):
    """A panel class ``idname`` in the AugMG tab of ``space``'s sidebar (the 3D viewport's N
    panel by default), titled ``label``, drawn by ``draw(layout, context)`` (whose docstring
    is the panel's). ``parent``: the idname of the panel it sits in; ``options``: its
    ``bl_options``; ``poll(context)``: whether it shows."""

    def draw_panel(self, context):
        draw(self.layout, context)

    attrs = {
        "__doc__": draw.__doc__,
        "bl_space_type": space,
        "bl_region_type": "UI",
        "bl_category": "AugMG",
        "bl_label": label,
        "draw": draw_panel,
    }
    if parent is not None:
        attrs["bl_parent_id"] = parent
    if options is not None:
        attrs["bl_options"] = options
    if poll is not None:
        attrs["poll"] = classmethod(lambda _cls, context: poll(context))
    return type(idname, (bpy.types.Panel,), attrs)


def draw_progress(layout, job, cancel_idname, text=None):
    """The job's progress bar (``text``: default title and percentage) and a Cancel button."""
    row = layout.row(align=True)
    if text is None:
        text = f"{job.title} {100 * job.fraction:.0f}%"
    row.progress(factor=job.fraction, type="BAR", text=text)
    row.operator(cancel_idname, text="", icon="CANCEL")


def draw_job(layout, job, cancel, run, text, icon):
    """With a running ``job``, its progress bar and the ``cancel`` operator's button, else the
    ``run`` operator's button (``text``, ``icon``): the button's properties, else None."""
    if job is not None:
        draw_progress(layout, job, cancel.bl_idname)
        return None
    return layout.operator(run.bl_idname, text=text, icon=icon)


def draw_status(layout, settings):
    """The section's status line (``settings.status``) when there is one."""
    if settings.status:
        layout.label(text=settings.status, icon="INFO")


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


class GridUIList:
    """Mixin of a UIList drawing an item as its icon alone in the grid layout, else as a row;
    its ``bl_idname`` is its class name. Subclasses set ``icon`` (or define the static method
    ``item_icon(item)``) and define the static method
    ``draw_row(context, layout, item, icon, index)``. The ``draw_item`` made for each subclass
    reads only ``layout_type`` of the list it is called for."""

    icon = ""

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        cls.bl_idname = cls.__name__

        def draw_item(self, context, layout, data, item, icon, active_data, active_prop, index):
            item_icon = cls.item_icon(item)
            if self.layout_type == "GRID":
                layout.alignment = "CENTER"
                layout.label(text="", icon=item_icon)
            else:
                cls.draw_row(context, layout, item, item_icon, index)

        cls.draw_item = draw_item

    @classmethod
    def item_icon(cls, _item):
        return cls.icon


def draw_list(layout, ui_list, data, items, index, rows, adders, remover):
    """The UI list ``ui_list`` of ``data``'s ``items`` (``index``: the active one's position)
    with a column of buttons beside it: one per (operator class, icon) of ``adders``, then
    (after a gap when there are several) the ``remover`` operator class's."""
    row = layout.row()
    row.template_list(ui_list.bl_idname, "", data, items, data, index, rows=rows)
    col = row.column(align=True)
    for op, icon in adders:
        col.operator(op.bl_idname, text="", icon=icon)
    if len(adders) > 1:
        col.separator()
    col.operator(remover.bl_idname, text="", icon="REMOVE")


def split_properties(layout):
    """Lay properties out as label and value columns, without animation decorators."""
    layout.use_property_split = True
    layout.use_property_decorate = False


def draw_save_load(layout, save_idname, load_idname, noun):
    """Save and Load buttons side by side ("Save <noun>", "Load <noun>")."""
    row = layout.row(align=True)
    row.operator(save_idname, text=f"Save {noun}", icon="EXPORT")
    row.operator(load_idname, text=f"Load {noun}", icon="IMPORT")
