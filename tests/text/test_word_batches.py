import torch

from tgt_dataset.text.encoder import load_text_encoder
from tgt_dataset.text.word_batches import build_inputs, chunk_words, pool_by_word, split_words, word_token_ids


def test_split_words_drops_punctuation():
    assert split_words("It's a big, round ball... Really!") == ["It's", "a", "big", "round", "ball", "Really"]
    assert split_words("  ") == []


def test_chunk_words_respects_the_token_budget():
    assert chunk_words([1, 2, 3, 1], max_tokens=6) == [(0, 2), (2, 4)]  # 4 tokens of room each
    assert chunk_words([1, 1], max_tokens=10) == [(0, 2)]
    assert chunk_words([9, 1], max_tokens=6) == [(0, 1), (1, 2)]  # an over-long word gets a chunk of its own


def test_build_inputs_matches_the_tokenizer():
    enc = load_text_encoder("tiny")
    words = ["Basketball", "isn't", "round", "?", "ok"]
    mine = build_inputs(enc.tokenizer, [word_token_ids(enc.tokenizer, words)], 64)
    ref = enc.tokenizer(words, is_split_into_words=True, return_tensors="pt")
    assert torch.equal(mine["input_ids"], ref["input_ids"])
    assert mine["word_index"][0].tolist() == [-1 if w is None else w for w in ref.word_ids(0)]


def test_pool_by_word_means_sub_tokens():
    x = torch.tensor([[[0.0], [1.0], [3.0], [5.0], [7.0]]])
    wi = torch.tensor([[-1, 0, 0, 1, -1]])
    assert pool_by_word(x, wi, 3)[0, :, 0].tolist() == [2.0, 5.0, 0.0]
