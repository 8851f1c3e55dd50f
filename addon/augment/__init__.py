"""The Augment section: augmented transitions found through the pose of a transition frame,
previewed, accepted into and discarded from the motion graph."""

from . import jobs, ops, panel, props, thumbnails

#: The modules, each after those it imports ("Reload Scripts" reloads them in this order).
MODULES = (props, thumbnails, jobs, ops, panel)

classes = props.classes + ops.classes + panel.classes

#: Registering the section (after its classes) is registering its scene settings.
register, unregister = props.register, props.unregister
