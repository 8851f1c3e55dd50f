"""The Motion Graph section: clips, building the graph, its histogram, walks through it."""

from . import histogram, jobs, ops, panel, props

#: The modules, each after those it imports ("Reload Scripts" reloads them in this order).
MODULES = (props, histogram, jobs, ops, panel)

classes = props.classes + ops.classes + panel.classes

#: Registering the section (after its classes) is registering its scene settings.
register, unregister = props.register, props.unregister
