defaults:
  - common
  - _self_
text: null                               # what the robot says (synthesised with the TTS, with word timings)
audio: null                              # or real speech: a WAV ...
words: null                              # ... with its word timings (Gentle JSON, TextGrid, Google STT, tgt JSON)
method: ours                             # ours | random | robot (the paper's baselines)
libraries: ${work}/libraries             # from `tgt build-libraries`
classifier: ${work}/models/classifier    # from `tgt train classifier`
word_selector: ${work}/models/word_selector
robot_library: null                      # gestureBot folder (tag_lab_word.txt + labanotation_library/); null: ../shared/realdata/robot_library
encoder: null                            # text encoder for the robot baseline and imagistic queries (null: packaged MiniLM)
tts: espeak
out: ${work}/generated/latest            # output folder (refuses to overwrite unless overwrite=true)
fps: 25
blend: 7                                 # frames of interpolation between gestures (authors: 7 at 25 fps)
smooth_sigma: 1.0                        # light Gaussian smoothing of the merged motion (frames)
rest_frames: 12                          # frames to return to rest at the end
video: true                              # stick-figure MP4 with the audio
recording: true                          # rerun .rrd with motion, audio, words and types
