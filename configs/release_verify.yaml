defaults:
  - common
  - _self_
path: ???                               # a release folder (<work>/releases/<version>)
