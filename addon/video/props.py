"""Scene settings of the sidebar's Reference Video section: the movie clips, how scene frames
map onto their frames, the action name Mark Action uses, the model file, and the summary of
the last training and recognition (the model itself lives in memory, see :mod:`.jobs`)."""

import bpy
from bpy.props import (
    BoolProperty,
    FloatProperty,
    IntProperty,
    PointerProperty,
    StringProperty,
)

from ..common.options import choice, item_list, readout, result_options, with_options

FRAME_MAPPINGS = (
    (
        "TIME",
        "Seconds",
        "A scene frame and a video frame match when they show the same moment, by the scene's "
        "and the clip's frame rates, from the clip's start frame (as the Video Sequencer plays "
        "a movie)",
        0,
    ),
    (
        "CLIP",
        "Clip Frames",
        "One scene frame per clip frame from the clip's start frame, whatever the frame rates "
        "(as the Movie Clip Editor and camera backgrounds show a clip)",
        1,
    ),
)

METHODS = (
    (
        "SIFT3D",
        "Motion Words",
        "The thesis's recogniser: salient moving points, 3D SIFT words, SVMs (fast; learns the "
        "look of the training clips)",
        0,
    ),
    (
        "POSE",
        "Body Pose",
        "Joints found by the BlazePose network in the followed performer, then SVMs on the "
        "body's movement (slower: one network pass per frame; needs the pose model)",
        1,
    ),
)


class AUGMG_PG_video_clip(bpy.types.PropertyGroup):
    """One reference video: a movie clip, labelled by the timeline markers over its frames."""

    clip: PointerProperty(
        name="Clip",
        type=bpy.types.MovieClip,
        description=(
            "The movie clip (its Start Frame places it on the timeline: the markers over its "
            "frames label it)"
        ),
    )
    use_train: BoolProperty(
        name="Train",
        description="Train the recogniser on this clip's marked frames",
        default=True,
    )


@with_options(
    item_list("clips", AUGMG_PG_video_clip, "clip_index", "Active Clip"),
    result_options("model_path", "model_key", "Model File", "Model Key", "recogniser", "trained"),
)
class AUGMG_PG_video_settings(bpy.types.PropertyGroup):
    """Reference video clips and options, and the summary of the model and recognition."""

    action: StringProperty(
        name="Action",
        description=(
            "Action name Mark Action gives the marker at the current frame (the action starts "
            "there and lasts until the next marker)"
        ),
    )
    frame_mapping: choice(
        "Frame Mapping",
        FRAME_MAPPINGS,
        "How scene frames (markers) line up with the frames of the clips",
    )

    method: choice("Method", METHODS, "What Train builds the recogniser from")

    # The model last trained or loaded, and the last recognition (read-only in the UI).
    model_labels: readout(StringProperty, "Actions")
    model_method: readout(StringProperty, "Recogniser Method")
    model_frames: readout(IntProperty, "Frames Trained On")
    recognised_clip: readout(StringProperty, "Recognised Clip")
    recognised_segments: readout(IntProperty, "Recognised Segments")
    accuracy: FloatProperty(
        name="Agreement",
        description="Fraction of the recognised frames that agree with the marked actions "
        "(-1: the clip had no marked frames)",
        default=-1.0,
        options=set(),
    )
    accuracy_frames: readout(IntProperty, "Frames Compared")


classes = (AUGMG_PG_video_clip, AUGMG_PG_video_settings)


def register():
    bpy.types.Scene.augmg_video = PointerProperty(type=AUGMG_PG_video_settings)


def unregister():
    del bpy.types.Scene.augmg_video
