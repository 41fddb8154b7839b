"""Label aggregation from many workers: majority vote, Dawid-Skene EM, and its one-coin variant.

Pure numpy on observation triplets `(item, worker, label)` (integer codes, one entry per judgement), so the
same code serves per-word, per-frame, per-gesture and plain categorical MTurk batches. Sums over observations
are `np.bincount`s, which keeps an EM iteration linear in the number of judgements (TED scale: ~10^5-10^6).

Dawid & Skene (1979): each worker j has a confusion matrix pi_j[k, l] = P(worker says l | truth k); EM
alternates item posteriors T[i, k] and maximum-a-posteriori confusion matrices under a Dirichlet prior that
favours the diagonal (so a worker with three judgements is not declared perfect or adversarial).
The one-coin model ties each worker to one accuracy a_j (errors spread evenly): far fewer parameters, which
suits sparse workers.

The class prior is a MAP estimate too, under a Dirichlet towards uniform with `class_prior_strength` x
(observed items) pseudo-counts per class. Left free (strength 0), EM's class prior follows the workers'
label frequencies; on noisy batches with shared confusions (real MTurk batches: the same hard class labelled
"neutral" by everyone) that prior then decides every split vote in favour of the frequent labels and EM
falls below majority vote. The default 1.0 keeps it close to uniform; ties and near-ties are then broken by
worker reliability, as intended.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tgt_dataset.errors import TgtError

METHODS = ("majority", "dawid_skene", "one_coin")


@dataclass
class Aggregation:
    method: str
    posterior: np.ndarray  # (n_items, K); rows of unobserved items equal the class prior
    labels: np.ndarray  # (n_items,) argmax class, -1 where an item has no judgement
    confusion: np.ndarray  # (n_workers, K, K): row = true class, column = given label
    class_prior: np.ndarray  # (K,)
    worker_accuracy: np.ndarray  # (n_workers,) P(correct) under the class prior
    n_observations: np.ndarray  # (n_items,) judgements per item
    n_iter: int = 0
    converged: bool = True
    log_likelihood: float = float("nan")

    @property
    def confidence(self) -> np.ndarray:
        """Posterior probability of the chosen label (NaN for unobserved items)."""
        conf = self.posterior.max(axis=1)
        return np.where(self.labels >= 0, conf, np.nan)


def check_observations(item, worker, label, n_items: int, n_workers: int, n_classes: int):
    item, worker, label = (np.asarray(a, dtype=np.int64).ravel() for a in (item, worker, label))
    if not (len(item) == len(worker) == len(label)):
        raise TgtError(f"observations must have equal lengths, got {len(item)}, {len(worker)}, {len(label)}")
    for name, a, hi in (("item", item, n_items), ("worker", worker, n_workers), ("label", label, n_classes)):
        if len(a) and (a.min() < 0 or a.max() >= hi):
            raise TgtError(f"observation {name} codes must lie in [0, {hi}), got {a.min()}..{a.max()}")
    if n_classes < 2:
        raise TgtError(f"need at least 2 classes, got {n_classes}")
    return item, worker, label


def vote_counts(item, label, n_items: int, n_classes: int, weight=None) -> np.ndarray:
    """(n_items, K) counts (or weighted sums) of each label per item."""
    w = np.ones(len(item)) if weight is None else np.asarray(weight, dtype=float)
    flat = np.bincount(item * n_classes + label, weights=w, minlength=n_items * n_classes)
    return flat.reshape(n_items, n_classes)


def _argmax_ties(scores: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Row argmax with ties broken at random (seeded), not always towards class 0."""
    best = scores.max(axis=1, keepdims=True)
    tied = np.isclose(scores, best, rtol=1e-9, atol=1e-12)
    noise = rng.random(scores.shape)
    return np.argmax(np.where(tied, noise, -1.0), axis=1)


def _empirical_confusion(item, worker, label, posterior, n_workers, n_classes, off=0.0, diag=0.0):
    """Expected counts C[j, k, l] = sum over j's judgements l of T[item, k], plus Dirichlet pseudo-counts."""
    k = n_classes
    counts = np.empty((n_workers, k, k))
    key = worker * k + label
    for t in range(k):
        counts[:, t, :] = np.bincount(key, weights=posterior[item, t], minlength=n_workers * k).reshape(n_workers, k)
    counts += off
    counts[:, np.arange(k), np.arange(k)] += diag
    return counts


def _normalise_rows(c: np.ndarray) -> np.ndarray:
    s = c.sum(axis=-1, keepdims=True)
    k = c.shape[-1]
    return np.where(s > 0, c / np.where(s > 0, s, 1.0), 1.0 / k)


def _accuracy(confusion: np.ndarray, prior: np.ndarray) -> np.ndarray:
    return np.einsum("jkk,k->j", confusion, prior)


def majority_vote(item, worker, label, n_items: int, n_workers: int, n_classes: int,
                  seed: int = 0) -> Aggregation:
    """Plurality per item; posterior = vote shares; ties broken at random with `seed`.
    Worker confusion is measured against the majority labels (for reporting only)."""
    item, worker, label = check_observations(item, worker, label, n_items, n_workers, n_classes)
    counts = vote_counts(item, label, n_items, n_classes)
    n_obs = counts.sum(axis=1)
    prior = counts.sum(axis=0) / max(counts.sum(), 1.0)
    post = np.where(n_obs[:, None] > 0, counts / np.maximum(n_obs, 1)[:, None], prior[None, :])
    labels = _argmax_ties(counts, np.random.default_rng(seed))
    labels = np.where(n_obs > 0, labels, -1)
    hard = np.zeros_like(post)
    ok = labels >= 0
    hard[np.flatnonzero(ok), labels[ok]] = 1.0
    conf = _normalise_rows(_empirical_confusion(item, worker, label, hard, n_workers, n_classes))
    return Aggregation("majority", post, labels, conf, prior, _accuracy(conf, prior), n_obs.astype(np.int64))


def _e_step(item, log_lik_obs, log_prior, n_items, n_classes):
    """log T up to a constant: log prior + sum over an item's judgements of log P(label | class)."""
    logt = np.empty((n_items, n_classes))
    for t in range(n_classes):
        logt[:, t] = np.bincount(item, weights=log_lik_obs[:, t], minlength=n_items)
    logt += log_prior[None, :]
    m = logt.max(axis=1, keepdims=True)
    post = np.exp(logt - m)
    z = post.sum(axis=1, keepdims=True)
    return post / z, float((m[:, 0] + np.log(z[:, 0])).sum())


def _class_prior(post: np.ndarray, observed: np.ndarray, strength: float) -> tuple[np.ndarray, float]:
    """MAP class prior under Dirichlet(strength * n_observed) per class; returns (prior, pseudo-count)."""
    k = post.shape[1]
    a = strength * float(observed.sum())
    return (post[observed].sum(axis=0) + a + 1.0) / (observed.sum() + k * (a + 1.0)), a


def dawid_skene(item, worker, label, n_items: int, n_workers: int, n_classes: int, *, max_iter: int = 100,
                tol: float = 1e-6, prior_diag: float = 2.0, prior_off: float = 1.0, class_prior_strength: float = 1.0,
                seed: int = 0) -> Aggregation:
    """Dawid-Skene EM initialised from majority vote. `prior_diag`/`prior_off` are Dirichlet pseudo-counts
    added to the diagonal / every cell of each confusion row (MAP estimate; 0/0 gives maximum likelihood)."""
    item, worker, label = check_observations(item, worker, label, n_items, n_workers, n_classes)
    mv = majority_vote(item, worker, label, n_items, n_workers, n_classes, seed=seed)
    post = mv.posterior
    observed = mv.n_observations > 0
    ll_old, converged, it = -np.inf, False, 0
    for it in range(1, max_iter + 1):
        # M-step
        prior, a = _class_prior(post, observed, class_prior_strength)
        conf = _normalise_rows(_empirical_confusion(item, worker, label, post, n_workers, n_classes,
                                                    off=prior_off, diag=prior_diag))
        # E-step
        log_conf = np.log(np.clip(conf, 1e-300, None))
        post, ll = _e_step(item, log_conf[worker, :, label], np.log(prior), n_items, n_classes)
        ll += float(((prior_off + np.eye(n_classes) * prior_diag) * log_conf).sum()) + a * float(np.log(prior).sum())
        if np.isfinite(ll_old) and abs(ll - ll_old) <= tol * max(1.0, abs(ll)):
            converged = True
            break
        ll_old = ll
    labels = np.where(observed, _argmax_ties(post, np.random.default_rng(seed)), -1)
    post = np.where(observed[:, None], post, prior[None, :])
    return Aggregation("dawid_skene", post, labels, conf, prior, _accuracy(conf, prior),
                       mv.n_observations, it, converged, ll)


def one_coin(item, worker, label, n_items: int, n_workers: int, n_classes: int, *, max_iter: int = 100,
             tol: float = 1e-6, prior_correct: float = 2.0, prior_wrong: float = 1.0, class_prior_strength: float = 1.0,
             seed: int = 0) -> Aggregation:
    """One-coin Dawid-Skene: worker j is right with probability a_j and otherwise picks any other label
    uniformly. a_j has a Beta(prior_correct, prior_wrong) prior (MAP)."""
    item, worker, label = check_observations(item, worker, label, n_items, n_workers, n_classes)
    mv = majority_vote(item, worker, label, n_items, n_workers, n_classes, seed=seed)
    post = mv.posterior
    observed = mv.n_observations > 0
    n_per_worker = np.bincount(worker, minlength=n_workers).astype(float)
    k = n_classes
    ll_old, converged, it = -np.inf, False, 0
    for it in range(1, max_iter + 1):
        prior, a = _class_prior(post, observed, class_prior_strength)
        right = np.bincount(worker, weights=post[item, label], minlength=n_workers)
        acc = (right + prior_correct - 1.0) / (n_per_worker + prior_correct + prior_wrong - 2.0)
        acc = np.clip(np.where(n_per_worker + prior_correct + prior_wrong - 2.0 > 0, acc, 1.0 / k), 1e-6, 1 - 1e-6)
        log_right, log_wrong = np.log(acc), np.log((1.0 - acc) / (k - 1))
        lik = np.repeat(log_wrong[worker][:, None], k, axis=1)
        lik[np.arange(len(item)), label] = log_right[worker]
        post, ll = _e_step(item, lik, np.log(prior), n_items, k)
        ll += float(((prior_correct - 1.0) * log_right + (prior_wrong - 1.0) * np.log1p(-acc)).sum()) \
            + a * float(np.log(prior).sum())
        if np.isfinite(ll_old) and abs(ll - ll_old) <= tol * max(1.0, abs(ll)):
            converged = True
            break
        ll_old = ll
    conf = np.repeat(((1.0 - acc) / (k - 1))[:, None, None], k, axis=1).repeat(k, axis=2)
    conf[:, np.arange(k), np.arange(k)] = acc[:, None]
    labels = np.where(observed, _argmax_ties(post, np.random.default_rng(seed)), -1)
    post = np.where(observed[:, None], post, prior[None, :])
    return Aggregation("one_coin", post, labels, conf, prior, acc, mv.n_observations, it, converged, ll)


def apply_model(fitted: Aggregation, item, worker, label, n_items: int, seed: int = 0) -> Aggregation:
    """Posteriors of new items under an already fitted worker model (an E-step with fitted confusions and
    class prior; majority vote for a majority fit). Used to label words and frames with the reliabilities
    learnt on gestures, which are closer to independent items than the words inside one gesture."""
    n_workers, k = fitted.confusion.shape[0], fitted.confusion.shape[1]
    item, worker, label = check_observations(item, worker, label, n_items, n_workers, k)
    if fitted.method == "majority":
        return majority_vote(item, worker, label, n_items, n_workers, k, seed=seed)
    n_obs = np.bincount(item, minlength=n_items)
    log_conf = np.log(np.clip(fitted.confusion, 1e-300, None))
    post, ll = _e_step(item, log_conf[worker, :, label], np.log(fitted.class_prior), n_items, k)
    observed = n_obs > 0
    labels = np.where(observed, _argmax_ties(post, np.random.default_rng(seed)), -1)
    post = np.where(observed[:, None], post, fitted.class_prior[None, :])
    return Aggregation(fitted.method, post, labels, fitted.confusion, fitted.class_prior, fitted.worker_accuracy,
                       n_obs.astype(np.int64), 0, True, ll)


def aggregate(method: str, item, worker, label, n_items: int, n_workers: int, n_classes: int,
              **options) -> Aggregation:
    """Dispatch by name: majority | dawid_skene | one_coin (options go to the method)."""
    fns = {"majority": majority_vote, "dawid_skene": dawid_skene, "one_coin": one_coin}
    if method not in fns:
        raise TgtError(f"unknown aggregation method {method!r}; expected one of {', '.join(METHODS)}")
    if method == "majority":
        options = {k: v for k, v in options.items() if k == "seed"}
    return fns[method](item, worker, label, n_items, n_workers, n_classes, **options)


@dataclass(frozen=True)
class EMParams:
    """The EM settings of dawid_skene and one_coin (configs/annotate_aggregate.yaml `em`)."""

    max_iter: int = 100
    tol: float = 1e-6
    prior_diag: float = 2.0  # one_coin: the Beta prior's a (prior_correct)
    prior_off: float = 1.0  # one_coin: its b (prior_wrong)
    class_prior_strength: float = 1.0


def em_options(method: str, em: EMParams) -> dict:
    """The keyword options of `aggregate(method, ...)` from the `em` settings (prior_diag / prior_off are
    one_coin's prior_correct / prior_wrong; majority takes none)."""
    if method == "majority":
        return {}
    base = {"max_iter": em.max_iter, "tol": em.tol, "class_prior_strength": em.class_prior_strength}
    if method == "one_coin":
        return {**base, "prior_correct": em.prior_diag, "prior_wrong": em.prior_off}
    return {**base, "prior_diag": em.prior_diag, "prior_off": em.prior_off}


def encode(values) -> tuple[np.ndarray, list]:
    """Strings (or any hashables) -> integer codes in order of first appearance, and the code book."""
    book: dict = {}
    codes = np.fromiter((book.setdefault(v, len(book)) for v in values), dtype=np.int64)
    return codes, list(book)
