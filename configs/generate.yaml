defaults:
  - common
  - _self_
text: null                               # what the robot says (synthesised with the TTS, with word timings)
audio: null                              # or real speech: a WAV ...
words: null                              # ... with its word timings (Gentle JSON, TextGrid, Google STT, tgt JSON)
method: ours                             # ours | random | robot (the paper's baselines)
libraries: ${ws:libraries}               # from `tgt build-libraries`
classifier: ${ws:classifier}             # from `tgt train classifier`
word_selector: ${ws:word_selector}
robot_library: null                      # gestureBot folder (tag_lab_word.txt + labanotation_library/); null: ../shared/realdata/robot_library
encoder: null                            # text encoder for the robot baseline and imagistic queries (null: packaged MiniLM)
tts: espeak
out: ${ws:generated}/latest              # output folder (refuses to overwrite unless overwrite=true)
fps: 25
preset: default                          # default (docs/decisions/generator.md) | paper (the authors' generator:
                                         #   5-word window, random member of the matched cluster, 7-frame linear blend)
blend: null                              # frames of each join between gestures (null: the preset's, 7)
join: null                               # hermite (position and velocity continuous) | linear (null: the preset's)
smooth_sigma: null                       # Gaussian smoothing of the merged motion in frames (null: preset's, 1 / 0)
window: null                             # classifier smoothing window in words (null: preset's: the trained one / 5)
sample: null                             # imagistic sampling: word | cluster (null: the preset's: word / cluster)
rest_pause_s: null                       # silent pauses this long go to rest (null: the preset's: 1.0 s / never)
torso_sigma: null                        # extra Gaussian smoothing of the torso joints, frames (null: preset's, 100 / 0)
no_gesture: null                         # hold (the entry's median pose) | motion (null: the preset's, hold / motion)
beat_shorten: null                       # interpolate | drop: how a beat squeezed onto its audio keyframes plays (null: the preset's, interpolate / drop)
beat_max_speedup: null                   # a beat plays at most this much faster than recorded (null: the preset's, 2.0 / 0 = off)
rest_frames: 12                          # frames to return to rest at the end
video: true                              # stick-figure MP4 with the audio
recording: true                          # rerun .rrd with motion, audio, words and types
