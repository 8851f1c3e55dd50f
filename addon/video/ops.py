"""Reference video operators: the clip list, action labels as timeline markers, training the
action recogniser and recognising a clip (in a background thread with progress and cancel, or
synchronously in background mode and from scripts, see :mod:`.jobs`), and saving/loading the
model.
"""

import os

import bpy
from bpy.props import CollectionProperty, StringProperty
from bpy_extras.io_utils import ImportHelper

from ..common import jobs, markers
from ..common.clips import active_item
from ..common.files import file_operators
from ..common.jobs import done, fail
from ..common.markers import PREFIX, is_recognised
from ..common.scene import set_scene_fps
from ..common.store import recognisers
from ..common.ui import RemoveActiveOperator, chosen_paths, require
from .jobs import SECTION, prepare_recognise, prepare_train, show_model

#: File name extension of saved models (any name works for loading).
MODEL_EXT = ".augmgrec"
MOVIE_GLOB = (
    "*.mp4;*.m4v;*.mov;*.avi;*.mkv;*.webm;*.mpg;*.mpeg;*.ogv;*.ogg;*.dv;*.flv;*.wmv;"
    "*.png;*.jpg;*.jpeg;*.tif;*.tiff;*.exr;*.bmp"
)


def _settings(context):
    return context.scene.augmg_video


# --------------------------------------------------------------------------------------------
# Clip list


def _add_item(settings, clip):
    item = settings.clips.add()
    item.clip = clip
    settings.clip_index = len(settings.clips) - 1
    return item


class AUGMG_OT_video_clip_load(bpy.types.Operator, ImportHelper):
    """Load movie files as movie clips and add them to the reference videos"""

    bl_idname = "augmg.video_clip_load"
    bl_label = "Load Reference Video"
    bl_description = (
        "Load movie files (or an image sequence) as movie clips and add them to the "
        "reference videos (a file already loaded is reused)"
    )
    bl_options = {"REGISTER", "UNDO"}

    filter_glob: StringProperty(default=MOVIE_GLOB, options={"HIDDEN"})
    files: CollectionProperty(type=bpy.types.OperatorFileListElement, options={"HIDDEN"})
    directory: StringProperty(subtype="DIR_PATH", options={"HIDDEN"})

    def execute(self, context):
        paths = chosen_paths(self)
        if not paths:
            return fail(self, "choose one or more movie files")
        paths = [os.path.abspath(bpy.path.abspath(p)) for p in paths]
        missing = [p for p in paths if not os.path.isfile(p)]
        if missing:
            return fail(self, f"no file {missing[0]}")
        before = {c.session_uid for c in bpy.data.movieclips}
        loaded = []
        try:
            for path in paths:
                clip = bpy.data.movieclips.load(path, check_existing=True)
                loaded.append(clip)
                if clip.frame_duration < 1 or not clip.fps > 0:
                    raise ValueError(f"Blender cannot read {path} as a video")
        except Exception as err:
            for clip in loaded:
                if clip.session_uid not in before:
                    bpy.data.movieclips.remove(clip)
            return fail(self, err)
        settings = _settings(context)
        for clip in loaded:
            _add_item(settings, clip)
        return done(self, f"Added {len(loaded)} clip(s)")


class AUGMG_OT_video_clip_add(bpy.types.Operator):
    """Add a movie clip of this file to the reference videos"""

    bl_idname = "augmg.video_clip_add"
    bl_label = "Add Movie Clip"
    bl_description = (
        "Add a movie clip of this file to the reference videos: the Movie Clip Editor's clip, "
        "else an empty entry to choose a clip in"
    )
    bl_options = {"REGISTER", "UNDO"}

    clip: StringProperty(name="Clip", description="Name of the movie clip (empty: see above)")

    def execute(self, context):
        clip = None
        if self.clip:
            clip = bpy.data.movieclips.get(self.clip)
            if clip is None:
                return fail(self, f"no movie clip named {self.clip!r}")
        else:
            clip = getattr(context, "edit_movieclip", None)
        _add_item(_settings(context), clip)
        return {"FINISHED"}


class AUGMG_OT_video_clip_remove(RemoveActiveOperator, bpy.types.Operator):
    """Remove the active clip from the reference videos (the movie clip stays in the file)"""

    bl_idname = "augmg.video_clip_remove"
    bl_label = "Remove Reference Video"
    bl_description = "Remove the active clip from the reference videos (the movie clip stays)"
    settings, items, index, what = "augmg_video", "clips", "clip_index", "clip"


class AUGMG_OT_video_match_scene(bpy.types.Operator):
    """Set the scene's frame rate and frame range to the active clip's"""

    bl_idname = "augmg.video_match_scene"
    bl_label = "Match Scene to Clip"
    bl_description = (
        "Set the scene's frame rate to the active clip's and its frame range to the clip's "
        "frames (then both frame mappings agree)"
    )
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        item = active_item(context.scene)
        return item is not None and item.clip is not None and item.clip.fps > 0

    def execute(self, context):
        scene = context.scene
        item = active_item(scene)
        if item is None or item.clip is None or not item.clip.fps > 0:
            return fail(self, "the active entry has no readable movie clip")
        clip = item.clip
        set_scene_fps(scene, float(clip.fps))
        scene.frame_start = int(clip.frame_start)
        scene.frame_end = int(clip.frame_start + clip.frame_duration - 1)
        return {"FINISHED"}


# --------------------------------------------------------------------------------------------
# Labels


class AUGMG_OT_video_mark_action(bpy.types.Operator):
    """Mark the current frame as the start of an action (a timeline marker named after it)"""

    bl_idname = "augmg.video_mark_action"
    bl_label = "Mark Action"
    bl_description = (
        "Add a timeline marker named after the action at the current frame: the action lasts "
        "until the next marker (name '-' ends an action without starting another). A label "
        "marker already at this frame is renamed"
    )
    bl_options = {"REGISTER", "UNDO"}

    action: StringProperty(name="Action", description="The action starting at this frame")

    def execute(self, context):
        scene = context.scene
        name = self.action.strip()
        if not name:
            return fail(self, "type the name of the action first")
        if is_recognised(name):
            return fail(self, f"action names must not start with {PREFIX!r} (Recognise's)")
        frame = scene.frame_current
        here = [m for m in scene.timeline_markers if m.frame == frame and not is_recognised(m.name)]
        if here:
            old = here[0].name
            here[0].name = name
            return done(self, f"Frame {frame}: {old!r} renamed to {name!r}")
        scene.timeline_markers.new(name, frame=frame)
        return done(self, f"Frame {frame}: {name!r} starts")


class AUGMG_OT_video_clear_recognised(bpy.types.Operator):
    """Remove the markers Recognise made (named augmg:...)"""

    bl_idname = "augmg.video_clear_recognised"
    bl_label = "Clear Recognised Markers"
    bl_description = "Remove the timeline markers Recognise made (named augmg:...), no other"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return any(is_recognised(m.name) for m in context.scene.timeline_markers)

    def execute(self, context):
        scene = context.scene
        ours = [m for m in scene.timeline_markers if is_recognised(m.name)]
        markers.remove_markers(scene, ours)
        s = _settings(context)
        s.recognised_clip, s.recognised_segments = "", 0
        s.accuracy, s.accuracy_frames = -1.0, 0
        return done(self, f"Removed {len(ours)} marker(s)")


# --------------------------------------------------------------------------------------------
# Train and recognise (modal with a thread; synchronous in background mode)


class _JobOperator(jobs.JobOperator):
    section = SECTION
    busy_message = "A reference video job is running"


class AUGMG_OT_video_train(_JobOperator, bpy.types.Operator):
    """Train the action recogniser on the marked reference videos"""

    bl_idname = "augmg.video_train"
    bl_label = "Train Action Recogniser"
    bl_description = (
        "Train the action recogniser on the ticked reference videos, labelled by the timeline "
        "markers over their frames (in the background: Esc or Cancel stops it and leaves the "
        "scene as it was); saves it to the model file when one is set"
    )

    def prepare(self, context):
        return prepare_train(context.scene)


class AUGMG_OT_video_recognise(_JobOperator, bpy.types.Operator):
    """Recognise the actions of the active reference video as timeline markers"""

    bl_idname = "augmg.video_recognise"
    bl_label = "Recognise Actions"
    bl_description = (
        "Recognise the actions of the active reference video: a timeline marker "
        "augmg:<action> at the start of every recognised segment, replacing those made over "
        "the same frames before (your own markers are kept); shows the agreement with your "
        "markers when the clip has some"
    )

    def prepare(self, context):
        return prepare_recognise(context.scene)

    @classmethod
    def poll(cls, context):
        scene = context.scene
        return cls.idle(context) and require(
            cls,
            (recognisers.available(scene), "Train or load an action recogniser first"),
            (active_item(scene) is not None, "Select a reference video"),
        )


AUGMG_OT_video_cancel = jobs.cancel_operator(
    "augmg.video_cancel", "Cancel", SECTION, "the training or recognition"
)


# --------------------------------------------------------------------------------------------
# Model files


def _show_loaded_model(scene, model):
    show_model(scene, model)
    scene.augmg_video.model_frames = 0


def _model_summary(settings):
    return settings.model_labels


AUGMG_OT_video_model_save, AUGMG_OT_video_model_load = file_operators(
    "augmg.video_model",
    recognisers,
    MODEL_EXT,
    ("action recogniser", "train", "model file"),
    _show_loaded_model,
    _model_summary,
)


classes = (
    AUGMG_OT_video_clip_load,
    AUGMG_OT_video_clip_add,
    AUGMG_OT_video_clip_remove,
    AUGMG_OT_video_match_scene,
    AUGMG_OT_video_mark_action,
    AUGMG_OT_video_clear_recognised,
    AUGMG_OT_video_train,
    AUGMG_OT_video_recognise,
    AUGMG_OT_video_cancel,
    AUGMG_OT_video_model_save,
    AUGMG_OT_video_model_load,
)
