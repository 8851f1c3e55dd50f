"""The Reference Video section: movie clips, action labels as timeline markers, training the
action recogniser and recognising a clip's actions."""

from . import jobs, ops, panel, props

#: The modules, each after those it imports ("Reload Scripts" reloads them in this order).
MODULES = (props, jobs, ops, panel)

classes = props.classes + ops.classes + panel.classes

#: Registering the section (after its classes) is registering its scene settings.
register, unregister = props.register, props.unregister
