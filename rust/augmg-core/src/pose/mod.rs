//! 2D pose (thesis §5.2.2-5.2.3): the 10-part body model, keypoint sources (the BlazePose
//! landmark network under tract, OpenPose / COCO / MediaPipe JSON, projected mocap), person
//! crops from motion boxes, and the viewpoint rules.

mod body;
mod crop;
mod error;
mod estimate;
mod formats;
mod keypoints;
mod landmarks;
mod matching;
mod mocap;
mod viewpoint;

pub use body::{
    aliases, body_index, map_names, normalize_name, BodyMap, JointSource, BODY_EXTRAS, BODY_JOINTS,
    BODY_PARTS,
};
pub use crop::{motion_box, sample_crop, BBox, CropRect, MotionBoxParams, RgbImage};
pub use error::PoseError;
pub use estimate::{estimate_pose, estimate_pose_from, PoseEstimate, PoseOptions, PosePass};
pub use formats::{parse_keypoints, read_keypoints};
pub use keypoints::{KeypointFormat, Keypoints, COCO17, MEDIAPIPE33, OPENPOSE18, OPENPOSE25};
pub use landmarks::{
    sigmoid, Landmark, LandmarkModel, LandmarkOutput, BODY_LANDMARKS, INPUT_SIZE, LANDMARK_COUNT,
};
pub use matching::{
    capped_part_cost, match_pose, match_pose_in_context, part_cost, part_features, pose_error_3d,
    MatchCandidate, MatchClip, MatchCost, MatchOptions, MatchView, PartFeatures,
};
pub use mocap::{facing, project_body, viewpoint_camera, Camera, SkeletonBodyMap, SkeletonPoint};
pub use viewpoint::{
    estimate_viewpoint, Viewpoint, ViewpointEstimate, DEPTH_SCALE, KNEE_RATIO, NOSE_RATIO,
    TOE_RATIO, WIDTH_RATIO,
};
