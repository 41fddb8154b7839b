"""The project's text side, shared by `training` and `library_build`: one module per job.

- `encoder`: loading the BERT-family encoder and its tokenizer from local folders; word vectors in context.
- `word_batches`: splitting text into words, batching words into token windows, pooling sub-tokens back to
  words.
- `word_probs`: the post-processing of word logits (softmax, sigmoid, window smoothing), numpy only.
- `model_folder`: the saved text-model folder (gesture-type classifier, imagistic word selector): its format,
  saving, the word head, and the readers the generator uses.

This package imports none of them; `encoder`, `word_batches` and `word_probs` import torch and transformers
only inside the functions that need them, `model_folder` imports torch (its word head is an nn.Module)."""
