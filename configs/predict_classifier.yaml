defaults:
  - common
  - _self_
model: ${ws:classifier}            # a classifier folder written by `tgt train classifier`
word_selector: auto                # auto: ${work}/models/word_selector when it exists; null: no selector scores; or a folder
text: ???                          # the text to label (mandatory), e.g. text="It was a huge round ball"
window: null                       # null: the model's smoothing window; 1 turns smoothing off
