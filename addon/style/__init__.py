"""The Style section: a behaviour model learned from the timeline's action markers, and
behaviour generated in that style through the motion graph."""

from . import jobs, ops, panel, props

#: The modules, each after those it imports ("Reload Scripts" reloads them in this order).
MODULES = (props, jobs, ops, panel)

classes = props.classes + ops.classes + panel.classes

#: Registering the section (after its classes) is registering its scene settings.
register, unregister = props.register, props.unregister
