defaults:
  - common
  - _self_
version: ???                            # X.Y.Z; an existing version is never overwritten
corpus: ${work}/annotated               # the annotated 3D corpus (the dataset itself)
out: ${work}/releases                   # releases land in <out>/<version>/
libraries: ${work}/libraries            # artifacts shipped with the release when they exist
classifier: ${work}/models/classifier
word_selector: ${work}/models/word_selector
lifter: ${work}/models/lifter
fgd_ae: ${work}/models/fgd_ae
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
