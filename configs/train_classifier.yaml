defaults:
  - common
  - _self_
corpus: ${ws:annotated}          # annotated corpus artifact (a `tgt synth` output folder works too: its corpus/)
out: ${ws:classifier}            # the model folder written (Hugging Face format, metrics, pictures)
encoder: null                    # null: the packaged all-MiniLM-L6-v2; a local BERT folder (e.g. bert-base-uncased); tiny: small random BERT (tests)
mode: frozen                     # frozen: encode once, cache word features, train the head (CPU); finetune: the whole encoder (GPU)
epochs: null                     # null: 15 (frozen) or 3 (finetune)
lr: null                         # null: 1e-3 (frozen head) or 3e-5 (finetune)
batch_size: null                 # texts per step; null: 32 (frozen) or 16 (finetune)
weight_decay: 0.01               # AdamW weight decay
patience: 4                      # stop after this many epochs without a better validation score (0: run all epochs)
class_weights: null              # null: the preset's (balanced / none); balanced: inverse class frequency in the loss (macro-F1 is the target); none
max_tokens: 256                  # longest sub-token sequence per forward pass; longer texts are cut into chunks
head_layers: [0, -1]             # frozen: encoder layers the word head reads (0: the embedding layer, -1: the last)
preset: default                  # default | paper (docs/reproducing.md): fills the keys left null: class_weights balanced /
                                 #   none, calibration paper / none, window auto / 5
calibration: null                # null: the preset's; a per-class logit bias fitted on validation so predicted type shares match: paper (TED Gesture-Type's 48/30/22) | validation (its labels') | none
window: null                     # null: the preset's; smoothing of the predictions over a sliding window of words: auto = the best of 5, 3, 1 on validation (5 is the paper's); or a number (1 = off)
augmentation:
  factor: 6                      # the training set is extended this many times (originals included; 1 = off)
  max_shift: 4                   # context shift: each end of a text's word window moves by up to this many words
  substitute_prob: 0.3           # chance that a No-Gesture word is swapped for another No-Gesture word
  aligner: 0.5                   # share of the new texts in aligner form: lower-case, unpunctuated, with fillers and repeats
  p_filler: 0.04                 # aligner form: "um", "uh", "you know", "like", "i mean", "so" before a word
  p_repeat: 0.02                 # aligner form: a word said twice
uncovered: ignore                # words in no gesture span: ignore (unlabelled, context only) | no_gesture
sources: []                      # keep gestures whose source starts with one of these, e.g. [ground_truth]; [] = all
split:
  by: auto                       # auto: the segments' split field when it has train and val/test, else video | field | video | speaker | text
  fractions: [0.8, 0.1, 0.1]     # train / val / test share of texts when re-splitting (whole videos or speakers)
progress: true                   # progress bars
