"""Style operators: learn a behaviour model from the timeline's action markers, generate
behaviour in that style through the motion graph onto the active armature (both as jobs, see
:mod:`.jobs`), and save or load the model.
"""

import os

import bpy
from bpy.props import StringProperty
from bpy_extras.io_utils import ExportHelper, ImportHelper

from ..common import jobs, native
from ..common.armature import active_armature
from ..common.files import FileFilter, WriteOperator
from ..common.jobs import done, fail
from ..common.options import WRITE_OPTIONS, with_options
from ..common.store import graphs
from ..common.ui import NEED_ARMATURE, NEED_GRAPH, require
from . import props
from .jobs import StyleJob, job_for, prepare_generate, prepare_learn
from .props import generate_options

#: File name extension of saved behaviour models (versioned JSON; any name loads).
MODEL_EXT = ".json"


def _settings(context):
    return context.scene.augmg_style


class _JobOperator(jobs.JobOperator):
    section = StyleJob.section
    busy_message = "A style job is running for this scene"


class AUGMG_OT_style_learn(_JobOperator, bpy.types.Operator):
    """Learn the style (a behaviour model) from the actions the timeline's markers label"""

    bl_idname = "augmg.style_learn"
    bl_label = "Learn Style"
    bl_description = (
        "Learn which action follows which, and for how long, from the timeline's markers "
        "(each named by its action, or augmg:<action>, where the action starts; the scene's "
        "end frame ends the last); in the background, Esc or Cancel stops it"
    )

    def prepare(self, context):
        return prepare_learn(context.scene)


@with_options(generate_options())
class AUGMG_OT_style_generate(_JobOperator, bpy.types.Operator):
    """Generate behaviour in the learned style onto the active armature as a new Action"""

    bl_idname = "augmg.style_generate"
    bl_label = "Generate Style"
    bl_description = (
        "Sample a sequence of actions from the style, play it through the motion graph and "
        "write it onto the active armature as a new Action (existing Actions are not "
        "changed), with a timeline marker at the start of every segment; in the background, "
        "Esc or Cancel stops it"
    )

    start: StringProperty(
        name="Start Action",
        description="The first action (empty: drawn from the style's start probabilities)",
    )

    @classmethod
    def poll(cls, context):
        return cls.idle(context) and require(
            cls,
            (active_armature(context) is not None, NEED_ARMATURE),
            (bool(_settings(context).model_json), "Learn or load a style first"),
            (graphs.available(context.scene), NEED_GRAPH),
        )

    def prepare(self, context):
        options = {name: getattr(self, name) for name in WRITE_OPTIONS}
        return prepare_generate(context, self.start, self.seconds, self.seed, **options)


AUGMG_OT_style_cancel = jobs.cancel_operator(
    "augmg.style_cancel", "Cancel", StyleJob.section, "the style learning or generation"
)


# --------------------------------------------------------------------------------------------
# Files


class AUGMG_OT_style_save(WriteOperator, bpy.types.Operator, ExportHelper):
    """Save the scene's style (behaviour model) to a JSON file"""

    bl_idname = "augmg.style_save"
    bl_label = "Save Style"
    bl_description = "Save the scene's style (its behaviour model) to a versioned JSON file"

    filename_ext = MODEL_EXT

    @classmethod
    def poll(cls, context):
        return bool(_settings(context).model_json)

    @staticmethod
    def write(context, path):
        model = props.model_of(_settings(context))
        if model is None:
            raise ValueError("the scene has no style; learn or load one first")
        model.save(path)


class AUGMG_OT_style_load(FileFilter, bpy.types.Operator, ImportHelper):
    """Load a saved style (behaviour model) as the scene's style"""

    bl_idname = "augmg.style_load"
    bl_label = "Load Style"
    bl_description = "Load a style (behaviour model) saved by AugMG as the scene's style"
    bl_options = {"REGISTER", "UNDO"}

    filename_ext = MODEL_EXT

    @classmethod
    def poll(cls, context):
        return job_for(context.scene) is None

    def execute(self, context):
        path = os.path.abspath(bpy.path.abspath(self.filepath))
        if not os.path.isfile(path):
            return fail(self, f"no file {path}")
        try:
            model = native.augmg().BehaviourModel.load(path)
        except Exception as err:
            return fail(self, f"{path}: {err}")
        s = _settings(context)
        props.store_model(s, model)
        s.segments = s.frames = 0
        s.status = f"Loaded {path}"
        return done(self, f"Loaded {path}: {len(model.labels)} actions")


classes = (
    AUGMG_OT_style_learn,
    AUGMG_OT_style_generate,
    AUGMG_OT_style_cancel,
    AUGMG_OT_style_save,
    AUGMG_OT_style_load,
)
