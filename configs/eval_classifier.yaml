defaults:
  - common
  - _self_
model: ${ws:classifier}            # a classifier folder written by `tgt train classifier`
corpus: ${ws:annotated}            # the corpus evaluated (another synthetic seed: all its texts; the training corpus: its test split)
train_corpus: null                 # null: the corpus recorded in the model's training_args.json (baselines and ablations train on it)
encoder: null                      # null: the encoder recorded in the model (for the ablation's retraining)
split: auto                        # auto | all | train | val | test
ablation: true                     # retrain with augmentation on/off and frozen/fine-tuned (window on/off is free)
ablation_finetune: auto            # auto: fine-tuned rows on a GPU, or on CPU when the training texts have <= finetune_max_words words; true; false
finetune_max_words: 2000           # CPU limit for auto fine-tuned rows (MiniLM fine-tunes 200-450 words/s on 2 cores: a few minutes a row)
ablation_seeds: 1                  # train each ablation variant with this many seeds (seed, seed+1, ...): mean +- sd
word_selector: auto                # auto: ${work}/models/word_selector when it exists; null: skip; or a folder
out: ${ws:eval}/classifier         # report.json and confusion.png; null: print only
progress: true                     # progress bars
