defaults:
  - common
  - _self_
path: ???             # any artifact directory (corpus, annotations, library, model, release)
