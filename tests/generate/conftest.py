import numpy as np
import pytest

from tgt_dataset.testing import CONCEPT_WORDS, LIBRARY_CORPUS, hash_embed, tiny_corpus

CONCEPTS = {w for ws in CONCEPT_WORDS.values() for w in ws}
LABELS = ("Beat", "Imagistic", "No-Gesture")


class FakeClassifier:
    """Concept words are Imagistic, 'so'/'then' No-Gesture, the rest Beat (sharp probabilities)."""

    labels = LABELS
    window = 1

    def word_probs(self, texts, smooth=True):
        out = []
        for t in texts:
            p = np.full((len(t), 3), 0.05)
            for i, w in enumerate(t):
                p[i, 1 if w in CONCEPTS else 2 if w in ("so", "then") else 0] = 0.9
            out.append(p)
        return out


class FakeSelector:
    threshold = 0.5

    def score_words(self, words):
        return np.array([0.9 if w in CONCEPTS else 0.1 for w in words])


@pytest.fixture(scope="session")
def gen_libs(tmp_path_factory):
    from library_build.imagistic import ImagisticParams
    from library_build.library import load_libraries
    from library_build.stage import build_libraries

    root = tmp_path_factory.mktemp("gen")
    corpus = tiny_corpus(root / "corpus", **LIBRARY_CORPUS, seed=3)
    build_libraries(corpus, root / "libraries", embed=hash_embed, imagistic=ImagisticParams(k_min=2, k_max=8),
                    progress=False)
    return load_libraries(root / "libraries", embed=hash_embed)


@pytest.fixture(scope="session")
def generator(gen_libs):
    from library_build.generate import Generator

    return Generator(gen_libs, FakeClassifier(), FakeSelector())
