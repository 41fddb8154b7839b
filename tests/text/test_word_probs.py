import numpy as np

from tgt_dataset.text.word_probs import sigmoid, smooth_probs, softmax, word_logits_from_token_logits


def test_smooth_probs_is_a_centred_clipped_window():
    p = np.eye(3)[[0, 0, 1, 2, 2, 2]]
    s = smooth_probs(p, 5)
    np.testing.assert_allclose(s[0], p[:3].mean(0))  # words 0..2 at the start
    np.testing.assert_allclose(s[2], p[0:5].mean(0))
    np.testing.assert_allclose(s[5], p[3:].mean(0))  # words 3..5 at the end
    np.testing.assert_allclose(smooth_probs(p, 1), p)
    np.testing.assert_allclose(smooth_probs(p, 2)[0], p[:2].mean(0))  # even window: one more word on the right
    assert smooth_probs(np.zeros((0, 3)), 5).shape == (0, 3)


def test_word_logits_are_the_mean_of_their_sub_tokens():
    tokens = np.array([[9.0, 9.0], [1.0, 2.0], [3.0, 4.0], [5.0, 0.0], [9.0, 9.0]])  # [CLS] w0 w0 w1 [SEP]
    np.testing.assert_allclose(word_logits_from_token_logits(tokens, [None, 0, 0, 1, None]), [[2, 3], [5, 0]])
    np.testing.assert_allclose(softmax(np.array([[0.0, np.log(3.0)]])), [[0.25, 0.75]])
    np.testing.assert_allclose(sigmoid(np.array([0.0])), [0.5])
