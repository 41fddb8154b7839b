import numpy as np
import pytest

from library_build.imagistic import ImagisticParams, build_imagistic_library, embed_words
from tgt_dataset.errors import TgtError
from tgt_dataset.testing import CONCEPT_WORDS, hash_embed
from tgt_dataset.testing.poses import concept_keys, imagistic_motion, pose_arms


def test_clusters_follow_the_concepts(built):
    _, stats = built
    s = stats["imagistic"]
    assert s["concepts"] == 6
    assert s["clusters"] == 6  # the silhouette over 2..12 finds the six concepts
    assert s["agreement"]["purity"] >= 0.95 and s["agreement"]["ari"] >= 0.9
    assert s["word_entries"] == s["entries"]  # one representative word per gesture, each found in its sentence


def test_a_concept_word_retrieves_a_gesture_of_that_concept(libs):
    lib = libs.imagistic
    known = {w.lower() for w in lib.words["word"]}
    hits = total = 0
    for concept, words in CONCEPT_WORDS.items():
        for w in words:
            if w in known:
                for seed in range(3):
                    r = lib.query([w], f"and then the {w} was there", rng=seed)[0]
                    total += 1
                    hits += lib.entries["concept"].iloc[r.entry] == concept
    assert total >= 10 and hits / total >= 0.95


def test_query_is_seeded_and_takes_indices_or_words(libs):
    lib = libs.imagistic
    w = lib.words["word"].iloc[0]
    sentence = ["we", "saw", "a", w, "today"]
    a = [r.entry for r in lib.query([w, 3], sentence, rng=np.random.default_rng(7))]
    b = [r.entry for r in lib.query([w, 3], sentence, rng=np.random.default_rng(7))]
    assert a == b and len(a) == 2
    r = lib.query(3, " ".join(sentence), rng=1, n_frames=33)[0]
    assert r.motion.shape == (33, 13, 3) and r.detail["word"].lower() == w.lower()
    assert r.detail["similarity"] == pytest.approx(1.0, abs=1e-5)  # the hash embedder ignores context
    assert r.detail["cluster"] == lib.entries["cluster"].iloc[r.entry]
    with pytest.raises(TgtError, match="not in the sentence"):
        lib.query(["zebra"], sentence)
    with pytest.raises(TgtError, match="outside"):
        lib.query([9], sentence)


def test_sampling_covers_the_cluster(libs):
    lib = libs.imagistic
    c = max(lib.members, key=lambda k: len(lib.members[k]))
    rng = np.random.default_rng(0)
    seen = {lib.sample_cluster(c, rng).entry for _ in range(200)}
    assert seen == set(lib.members[c].tolist())


def test_embedding_dimension_mismatch_is_reported(libs):
    with pytest.raises(TgtError, match="-d"):
        libs.imagistic.query_embedding(np.ones(5, np.float32))


def test_words_missing_from_the_transcript_are_reported():
    from library_build.clips import GestureClip
    m = pose_arms(imagistic_motion(np.random.default_rng(0), concept_keys(
        np.random.default_rng(1), 1)[0], 30))
    clips = [GestureClip(id=f"i{i}", segment="s", type="Imagistic", start=0, end=1.2, motion=m, fps=25.0,
                         words=("ball", "cat"), sentence=("the", "ball"), word_positions=(1, -1)) for i in range(3)]
    built = build_imagistic_library(clips, hash_embed, ImagisticParams(k=1), progress=False)
    assert len(built.tables["words"]) == 3
    assert (built.rejects["reason"] == "word_not_in_transcript").sum() == 3
    assert set(built.rejects["kind"]) == {"word"}


def test_one_encoder_call_per_sentence():
    from library_build.clips import GestureClip
    calls = []

    def embed(words):
        calls.append(tuple(words))
        return hash_embed(words)

    m = np.zeros((20, 13, 3), np.float32)
    clips = [GestureClip(id=f"i{i}", segment="s", type="Imagistic", start=0, end=1, motion=m, fps=25.0,
                         words=(w,), sentence=("a", "ball", "and", "a", "wall"), word_positions=(p,))
             for i, (w, p) in enumerate([("ball", 1), ("wall", 4), ("ball", 1)])]
    rows, emb, rejects = embed_words(clips, embed, progress=False)
    assert len(calls) == 1 and emb.shape == (3, 32) and not rejects
    assert np.allclose(np.linalg.norm(emb, axis=1), 1.0)


def test_word_sampling_stays_with_the_matched_words(libs):
    lib = libs.imagistic
    w = lib.words["word"].iloc[0]
    q = lib.embeddings[0]
    sim = lib.embeddings @ q
    rng = np.random.default_rng(3)
    for _ in range(30):
        r = lib.query_embedding(q, rng, sample="word", margin=0.2)
        words_there = lib.words[lib.words["entry"] == r.entry].index
        assert (sim[words_there] >= sim.max() - 0.2 - 1e-6).any()
        assert r.detail["cluster"] == lib.word_cluster[0] and r.detail["word"] == w
    r = lib.query_embedding(q, rng, sample="cluster")
    assert r.detail["candidates"] == len(lib.members[r.detail["cluster"]])
    with pytest.raises(TgtError, match="sample"):
        lib.query_embedding(q, rng, sample="nearest")


def test_paper_sampling_is_as_good_as_its_clusters(libs):
    """With pure clusters (the test corpus), sampling anywhere in the cluster keeps the concept too."""
    lib = libs.imagistic
    hits = total = 0
    for row in range(len(lib.words)):
        r = lib.query_embedding(lib.embeddings[row], rng=row, sample="cluster")
        total += 1
        hits += lib.entries["concept"].iloc[r.entry] == lib.entries["concept"].iloc[lib.word_entry[row]]
    assert hits / total >= 0.95
