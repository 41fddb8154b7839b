defaults:
  - common
  - _self_
corpus: ${ws:annotated}            # annotated corpus artifact (a `tgt synth` output folder works too: its corpus/)
out: ${ws:word_selector}           # the model folder written (Hugging Face format, metrics, curves)
encoder: null                      # null: the packaged all-MiniLM-L6-v2; a local BERT folder; tiny: small random BERT (tests)
mode: frozen                       # frozen: cached features, train the head (CPU); finetune: whole encoder, per-token BCE (GPU)
epochs: null                       # null: 15 (frozen) or 3 (finetune)
lr: null                           # null: 1e-3 (frozen head) or 3e-5 (finetune)
batch_size: null                   # texts per step; null: 32 (frozen) or 16 (finetune)
weight_decay: 0.01                 # AdamW weight decay
patience: 4                        # stop after this many epochs without a better validation score (0: run all epochs)
class_weights: none                # none: plain BCE as in the paper; balanced: positive weight = negatives / positives
max_tokens: 256                    # longest sub-token sequence per forward pass; longer texts are cut into chunks
head_layers: [0, -1]               # frozen: encoder layers the word head reads (0: the embedding layer, -1: the last)
texts: with_remark                 # with_remark: texts with an Imagistic gesture's representative words (the authors'); all
preset: default                    # default | paper (docs/reproducing.md): fills aligner when null (1 / 0)
aligner: null                      # null: the preset's; aligner-form copies of each training text (lower-case, unpunctuated, fillers; 0: none)
threshold: auto                    # auto: the score threshold with the best validation F1; or a number in (0, 1)
sources: []                        # keep gestures whose source starts with one of these; [] = all
split:
  by: paper                        # paper: test/val get sizes[2]/sizes[1] texts (scaled when fewer), by video | auto | field | video | speaker | text
  sizes: [1000, 112, 279]          # the paper's train / val / test texts
  fractions: [0.8, 0.1, 0.1]       # shares used by the other split modes
progress: true                     # progress bars
