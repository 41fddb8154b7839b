defaults:
  - common
  - _self_
design: parallel                         # parallel (HEMVIP-like: every system of one speech on a page, 0-100 sliders)
                                         #   | pairwise (A/B with "no preference", as the paper's robot study)
question: human_likeness                 # human_likeness | appropriateness (| diversity, pairwise): one question per study
question_text: ""                        # the wording shown ("": the paper's wording of `question`)
systems: [ground_truth, ours, random, robot]
                                         # ground_truth | ours | ours_paper | random | robot | yoon2019 |
                                         #   gesticulator (`tgt train baseline`; baselines below) | name:<folder of
                                         #   `tgt generate` outputs, one per item: <folder>/<item id>/motion.npz>
                                         #   | name:<folder of <item or take>.bvh or .npy> (GENEA submissions; npy below)
npy:                                     # what other systems' .npy joint arrays hold (as in `tgt eval motion`)
  fps: null                              # their frame rate (a .npy has none; GENEA's are 30)
  skeleton: canonical                    # joint order: a skeleton of tgt_dataset/skeletons.py ...
  joints: null                           # ... or the joint names in order (a list, or a file of them)
  unit: m                                # m | cm | mm | inch | cmu
bvh_unit: auto                           # other systems' BVH: auto (from the rest pose, as ingest) | m | cm | mm | inch
baselines:                               # model folders of `tgt train baseline` for the systems yoon2019 and gesticulator
  yoon2019: null                         #   null: the workspace's, ${work}/models/baselines/yoon2019
  gesticulator: null                     #   null: ${work}/models/baselines/gesticulator
pairs: null                              # pairwise: the pairs compared, e.g. [[ours,robot],[ground_truth,robot]]
                                         #   (null: every pair of systems)
answers: null                            # pairwise: five (null: five; the GENEA leaderboard's left/right clearly /
                                         #   slightly better, they are equal) | three (left / no preference / right)
reasons: null                            # pairwise five: ask why (the leaderboard's reasons for human_likeness and
                                         #   appropriateness; null: when the question has a list) | true | false
segments: null                           # held-out segments studied (seeded choice among those with 3D and speech);
                                         #   null: the preset's (8 / 30, the paper's)
clip_s: null                             # choose the segments nearest this length, s (null: the preset's: any / 10,
                                         #   the paper's clips of about 10 s)
texts: null                              # or a list of texts (spoken by the TTS; no ground_truth then)
corpus: ${ws:heldout}/corpus             # held-out corpus: its 3D is the ground truth (`tgt demo` makes this one)
audio_dir: ${ws:heldout}/audio           # the segments' own speech: <video>.wav
split: all                               # segments of this split (test | val | train | all)
sessions: 10                             # HITs: each shows every page, pages and stimuli in its own random order
attention:
  mismatch: 1                            # mismatched-speech stimuli (another item's motion under this speech)
  given: 1                               # pages with a stimulus asking for a given answer (rating or "no preference")
  tolerance: 5                           # a given rating passes within +- this
  reference: ground_truth                # whose motion the mismatched stimulus shows (absent: the first system)
audio: null                              # stimuli carry the speech (null: the preset's: true / false for human_likeness, as the paper;
                                         #   the mismatched-speech check needs the speech)
size: 320                                # stimulus videos are size x size pixels
figure: null                             # avatar | robot: every system (ground truth too) as the paper's robot plays
                                         #   it: its score -> the robot's joint angles (limits) -> robot figure
                                         #   (null: the preset's: avatar / robot when the systems are ours and robot)
media_base_url: ""                       # URL prefix where media/ will be uploaded ("": relative paths)
libraries: ${ws:libraries}               # the generator's inputs (as in `tgt eval motion`)
classifier: ${ws:classifier}
word_selector: ${ws:word_selector}
robot_library: null                      # null: ../shared/realdata/robot_library when present
encoder: null
tts: espeak                              # for texts=
preset: default                          # settings of `ours` (generate.yaml keys below override it); paper also
                                         #   fills segments, clip_s, audio when null (docs/reproducing.md)
blend: null
join: null
smooth_sigma: null
window: null
sample: null
rest_pause_s: null
fps: 25
out: ${ws:study}                         # the study folder (hit.html, input.csv, media/, preview/, private/)
