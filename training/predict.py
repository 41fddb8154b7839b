"""Prediction with the saved text models, and the post-processing a plain-transformers user applies.

The readers live in tgt_dataset.text_encoder (so the generator can use them without importing `training`);
this module re-exports them. With transformers alone (no tgt installed):
    model = AutoModelForTokenClassification.from_pretrained(dir); tok = AutoTokenizer.from_pretrained(dir)
    enc = tok(words, is_split_into_words=True, return_tensors="pt")
    token_logits = model(**enc).logits[0]
then `word_probs_from_token_logits(token_logits, enc.word_ids(), window=config.smoothing_window)`:
mean of each word's sub-token logits -> softmax -> mean over a centred window of `smoothing_window` words
(narrower at the text's ends) -> argmax is the type. The word selector: sigmoid of the word's mean logit."""

from tgt_dataset.text_encoder import (GestureTypeClassifier, WordSelector, encode_words_in_context,  # noqa: F401
                                      load_classifier, load_word_selector, model_word_logits, sigmoid,
                                      smooth_probs, softmax, split_words, word_logits_from_token_logits,
                                      word_probs_from_token_logits)
