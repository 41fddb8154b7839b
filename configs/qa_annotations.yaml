defaults:
  - common
  - _self_
corpus: ${work}/annotated         # a corpus with gestures (the annotated corpus shows the consensus)
segment: ""                       # segment id to show ("" = the first segment with gestures)
annotations: ${work}/annotations  # the import artifact, for each worker's spans ("" = do not show workers)
out: ${work}/qa/annotations.rrd   # the rerun recording to write
video_dir: null                   # folder with <video>.mp4 to show the frame under the 2D skeleton (null = skeleton only)
stream_2d: 2d                     # 2D pose stream drawn in image space
stream_3d: 3d                     # 3D pose stream drawn in 3D
spawn: false                      # open the rerun viewer on the recording
screenshot: null                  # write a PNG of the timeline view here (rerun's --screenshot-to when a display exists, else matplotlib)
