defaults:
  - common
  - _self_
version: ???                            # X.Y.Z; an existing version is never overwritten
corpus: ${ws:annotated}                 # the annotated 3D corpus (the dataset itself)
out: ${ws:releases}                     # releases land in <out>/<version>/
libraries: ${ws:libraries}              # artifacts shipped with the release when they exist
classifier: ${ws:classifier}
word_selector: ${ws:word_selector}
lifter: auto                            # auto: the lifter that lifted the corpus (by its provenance and sha256; the packaged one too), else the workspace's; or a folder; null: none
fgd_ae: ${ws:fgd_ae}
name: TED Gesture-Type
license: cc-by-nc-4.0
notes: ""
citation: |
  @inproceedings{teshima2022gesture,
    title   = {Deep Gesture Generation for Social Robots Using Type-Specific Libraries},
    author  = {Teshima, Hitoshi and Wake, Naoki and Thomas, Diego and Nakashima, Yuta and Kawasaki, Hiroshi and Ikeuchi, Katsushi},
    year    = {2022},
    booktitle = {IEEE/RSJ International Conference on Intelligent Robots and Systems (IROS)}
  }
