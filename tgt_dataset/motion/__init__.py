"""Motion analysis as pure array functions: Labanotation, motion-energy keyframes, scores and their files,
playback, Labanotation distance, time warping and merging (docs/motion.md)."""

from .distance import ScoreBank, laban_distance
from .keyframes import fill_gaps, motion_energy, naive_keyframes, peak_indices, total_keyframes
from .laban import (CANONICAL_JOINTS, DIRECTIONS, KINECT_JOINTS, LEVELS, LIMBS, STATES, labanotation,
                    labanotation_from_positions, state_code, state_symbol)
from .playback import play_score
from .scores import Score, read_score, score_from_frames, write_score
from .warp import merge_gestures, warp_to_keyframes

__all__ = ["CANONICAL_JOINTS", "DIRECTIONS", "KINECT_JOINTS", "LEVELS", "LIMBS", "STATES", "Score", "ScoreBank",
           "fill_gaps", "laban_distance", "labanotation", "labanotation_from_positions", "merge_gestures",
           "motion_energy", "naive_keyframes", "peak_indices", "play_score", "read_score",
           "score_from_frames", "state_code", "state_symbol", "total_keyframes", "warp_to_keyframes",
           "write_score"]
