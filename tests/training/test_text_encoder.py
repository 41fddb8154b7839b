import numpy as np
import torch

from tgt_dataset.text_encoder import (build_inputs, chunk_words, encode_word_lists, encode_words_in_context,
                                      load_text_encoder, pool_by_word, split_words, word_token_ids)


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


def test_words_in_context():
    a = encode_words_in_context(["the", "ball", "is", "round"], "tiny")
    b = encode_words_in_context(["a", "red", "ball"], "tiny")
    assert a.shape == (4, 32) and a.dtype == np.float32
    assert not np.allclose(a[1], b[2])  # the same word, another sentence: another vector
    assert encode_words_in_context([], "tiny").shape == (0, 32)


def test_long_texts_are_chunked():
    enc = load_text_encoder("tiny", max_tokens=8)  # 6 tokens of room per chunk
    words = ["one", "two", "three", "four", "five", "six", "seven", "eight", "nine"]
    long = encode_word_lists([words], enc)[0]
    assert long.shape == (9, 32) and np.abs(long).sum(axis=1).min() > 0
    first = encode_word_lists([words[:6]], enc)[0]
    np.testing.assert_allclose(long[:6], first, atol=1e-5)  # the first chunk is encoded on its own
