import subprocess
import sys

import numpy as np

from tgt_dataset.text.encoder import encode_word_lists, encode_words_in_context, load_text_encoder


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


def test_import_is_light_and_loading_goes_offline():
    """Importing the encoder, the word batching and the post-processing loads neither torch nor transformers
    and leaves the environment alone; the first load switches the hub offline before transformers loads."""
    code = ("import os, sys\n"
            "import tgt_dataset.text.encoder as e, tgt_dataset.text.word_batches, tgt_dataset.text.word_probs\n"
            "assert 'torch' not in sys.modules and 'transformers' not in sys.modules, sorted(sys.modules)\n"
            "assert 'HF_HUB_OFFLINE' not in os.environ and 'TRANSFORMERS_OFFLINE' not in os.environ\n"
            "e.load_tokenizer(e.TINY)\n"
            "import huggingface_hub.constants as c\n"
            "assert os.environ['HF_HUB_OFFLINE'] == os.environ['TRANSFORMERS_OFFLINE'] == '1' and c.HF_HUB_OFFLINE\n")
    env = {"PATH": "/usr/bin:/bin"}
    r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
