"""The paper's two comparison systems, trained on a `tgt` corpus: Yoon et al. 2019 (text to gesture: a
bidirectional GRU over word embeddings, a GRU decoder with Bahdanau attention) and Kucherenko et al. 2020
(Gesticulator: per-frame speech spectrogram and contextual text features, a fully connected autoregressive
decoder with FiLM conditioning on the previous poses).

Sizes and training settings are the authors' releases' (docs/decisions/baselines.md lists them, where they come
from and every place we differ). Both predict the same pose representation: the unit directions of the 12 bones of
the canonical skeleton (z-scored with the training mean and sd), turned back into joint positions with the training
corpus's median bone lengths, so their motion is on the evaluation skeleton (canonical, root-relative metres) at
the evaluation frame rate. The code is ours, written from the papers' descriptions and the releases' configs.
"""

from __future__ import annotations

import json
import logging
import math
import re
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import numpy as np

from tgt_dataset.errors import InputError, TgtError
from tgt_dataset.skeletons import CANONICAL

log = logging.getLogger(__name__)

NAMES = ("yoon2019", "gesticulator")
STAGE = "train_baseline"
CONFIG_FILE = "config.json"
WEIGHTS_FILE = "model.pt"
CHILDREN = np.array([c for c, p in enumerate(CANONICAL.parents) if p >= 0])
PARENTS = np.array([CANONICAL.parents[c] for c in CHILDREN])
POSE_DIM = 3 * len(CHILDREN)


# -- settings (configs/train_baseline.yaml) ------------------------------------------------------------------
@dataclass(frozen=True, kw_only=True)
class YoonSettings:
    """Yoon et al. 2019 as the authors' release (youngwoo-yoon/Co-Speech_Gesture_Generation, config/seq2seq.yml)."""

    hidden: int = 200  # GRU hidden units, encoder (each direction, summed) and decoder
    layers: int = 2  # GRU layers of the encoder and the decoder
    dropout: float = 0.1
    n_poses: int = 40  # frames per training window
    n_pre_poses: int = 10  # seed frames given to the decoder (the previous window's end at generation)
    stride: int = 10  # training windows start every this many frames
    epochs: int = 100
    batch_size: int = 64
    lr: float = 0.0005
    l1_weight: float = 20.0  # loss = l1_weight * L1 + cont_weight * continuity + var_weight * variance
    cont_weight: float = 0.1
    var_weight: float = 0.5


@dataclass(frozen=True, kw_only=True)
class GesticulatorSettings:
    """Gesticulator as the authors' release (Svito-zar/gesticulator, gesticulator/config/default_model_config.yaml)."""

    n_mels: int = 64  # log mel spectrogram bands (100 - 7500 Hz), one frame per motion frame
    past_context: int = 10  # speech frames before the predicted one
    future_context: int = 20  # ... and after it
    sequence_length: int = 40  # predicted frames per training sequence
    speech_enc_frame_dim: int = 124  # per-frame speech encoding
    full_speech_enc_dim: int = 612  # the encoding of the whole context window
    first_l_sz: int = 256  # the hidden layer FiLM conditions (n_layers 1 in the release)
    n_prev_poses: int = 3  # autoregression: the poses the FiLM conditioning sees
    dropout: float = 0.2
    dropout_multiplier: float = 4.0  # the conditioning layer's dropout is dropout * this
    vel_coef: float = 0.6  # loss = MSE(pose) + vel_coef * MSE(velocity)
    n_epochs_with_no_autoregression: int = 7
    teacher_period: int = 16  # with autoregression, the true previous poses are fed on 2 of every this many frames
    epochs: int = 50
    batch_size: int = 64
    lr: float = 0.0001


# -- pose representation -------------------------------------------------------------------------------------
def bone_directions(motion: np.ndarray) -> np.ndarray:
    """(T, 13, 3) joint positions -> (T, 36) unit directions of the 12 bones (NaN where a joint is missing)."""
    m = np.asarray(motion, np.float64)
    d = m[:, CHILDREN] - m[:, PARENTS]
    n = np.linalg.norm(d, axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        u = np.where(n > 1e-9, d / n, np.nan)
    return u.reshape(len(m), -1)


def bone_lengths(motions: list[np.ndarray]) -> np.ndarray:
    """Median length of each bone over the training motion, (12,)."""
    vals = np.concatenate([np.linalg.norm(m[:, CHILDREN] - m[:, PARENTS], axis=-1) for m in motions])
    return np.nanmedian(vals, axis=0)


def positions_from(directions: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """(T, 36) bone directions (renormalised) and (12,) lengths -> (T, 13, 3) positions, the pelvis at 0."""
    d = np.asarray(directions, np.float64).reshape(len(directions), len(CHILDREN), 3)
    n = np.linalg.norm(d, axis=-1, keepdims=True)
    d = np.where(n > 1e-9, d / np.maximum(n, 1e-9), 0.0) * np.asarray(lengths)[None, :, None]
    out = np.zeros((len(d), CANONICAL.n_joints, 3))
    for k, (c, p) in enumerate(zip(CHILDREN, PARENTS)):  # parents come before their children in CANONICAL
        out[:, c] = out[:, p] + d[:, k]
    return out.astype(np.float32)


# -- speech features -----------------------------------------------------------------------------------------
MEL_SR = 22050  # Gesticulator computed its spectrogram with librosa's default rate


def _mel(f):
    """Slaney's mel scale (linear below 1 kHz, logarithmic above), as librosa's default."""
    f = np.asarray(f, np.float64)
    lin = f / (200.0 / 3)
    return np.where(f >= 1000.0, 15.0 + np.log(np.maximum(f, 1e-9) / 1000.0) / (np.log(6.4) / 27.0), lin)


def _hz(m):
    m = np.asarray(m, np.float64)
    return np.where(m >= 15.0, 1000.0 * np.exp((np.log(6.4) / 27.0) * (m - 15.0)), m * (200.0 / 3))


def mel_filters(sr: int, n_fft: int, n_mels: int, fmin: float, fmax: float) -> np.ndarray:
    """(n_mels, n_fft // 2 + 1) triangular filters, each normalised to unit area (Slaney)."""
    freqs = np.linspace(0, sr / 2, n_fft // 2 + 1)
    edges = _hz(np.linspace(_mel(fmin), _mel(fmax), n_mels + 2))
    w = np.zeros((n_mels, len(freqs)))
    for i in range(n_mels):
        lo, c, hi = edges[i], edges[i + 1], edges[i + 2]
        w[i] = np.maximum(0, np.minimum((freqs - lo) / (c - lo), (hi - freqs) / (hi - c)))
        w[i] *= 2.0 / (hi - lo)
    return w


def log_mel(audio: np.ndarray, sr: int, fps: float, n_frames: int, n_mels: int = 64) -> np.ndarray:
    """(n_frames, n_mels) log mel power spectrogram, frame k centred at k / fps: Gesticulator's features (librosa
    melspectrogram: 22.05 kHz, 2048-point FFT, Hann window, 100 - 7500 Hz, log(S + 1e-10)), computed with numpy."""
    from math import gcd

    from scipy.signal import resample_poly

    a = np.asarray(audio, np.float64).ravel()
    if sr != MEL_SR and len(a):
        g = gcd(int(sr), MEL_SR)
        a = resample_poly(a, MEL_SR // g, int(sr) // g)
    n_fft = 2048
    hop = MEL_SR / fps
    pad = np.concatenate([np.zeros(n_fft // 2), a, np.zeros(n_fft // 2 + int(hop * (n_frames + 1)))])
    starts = np.round(np.arange(n_frames) * hop).astype(int)
    window = np.hanning(n_fft + 1)[:-1]
    frames = np.stack([pad[s:s + n_fft] for s in starts]) * window if n_frames else np.zeros((0, n_fft))
    power = np.abs(np.fft.rfft(frames, axis=1)) ** 2
    return np.log(power @ mel_filters(MEL_SR, n_fft, n_mels, 100.0, 7500.0).T + 1e-10).astype(np.float32)


def syllables(word: str) -> int:
    """A rough English syllable count: groups of vowels, a silent final e dropped; at least 1."""
    w = re.sub(r"[^a-z]", "", word.lower())
    groups = re.findall(r"[aeiouy]+", w)
    n = len(groups) - (1 if w.endswith("e") and len(groups) > 1 and not w.endswith("le") else 0)
    return max(1, n)


SILENCE_VALUE = -15.0  # Gesticulator's text encoding of a silent frame (every dimension)


def text_frames(words, vectors: np.ndarray, fps: float, n_frames: int) -> np.ndarray:
    """(n_frames, d + 5): each frame's word vector and Gesticulator's 5 timing features (time since the word
    began, time left, its duration, progress through it, syllables per decisecond; times in deciseconds); a
    frame outside every word: SILENCE_VALUE and zeros."""
    d = vectors.shape[1] if len(vectors) else 0
    out = np.zeros((n_frames, d + 5), np.float32)
    out[:, :d] = SILENCE_VALUE
    for w, v in zip(words, vectors):
        a, b = int(math.floor(w.start * fps)), int(math.ceil(w.end * fps))
        dur = max(w.end - w.start, 1e-3) * 10.0
        for f in range(max(a, 0), min(max(b, a + 1), n_frames)):
            t = f / fps * 10.0 - w.start * 10.0
            out[f, :d] = v
            out[f, d:] = (t, dur - t, dur, t / dur, syllables(w.text) / dur)
    return out


class WordVectors:
    """The project's text encoder (tgt_dataset/text/encoder.py) as the baselines' text input: `static` gives a
    word the mean of its sub-tokens' rows of the encoder's input embedding table (context-free, as the fastText
    vectors Yoon et al. used); `contextual` its last-layer vector in the clip's words (as Gesticulator's BERT)."""

    def __init__(self, spec, device: str = "cpu"):
        from tgt_dataset.text.encoder import load_text_encoder

        self.spec = spec
        self.enc = load_text_encoder(spec, device)
        self._table = self.enc.model.get_input_embeddings().weight.detach().cpu().numpy()
        self._cache: dict[str, np.ndarray] = {}

    @property
    def dim(self) -> int:
        return int(self._table.shape[1])

    def static(self, words: list[str]) -> np.ndarray:
        out = []
        for w in words:
            key = w.lower()
            if key not in self._cache:
                ids = self.enc.tokenizer(key, add_special_tokens=False)["input_ids"] or \
                    [self.enc.tokenizer.unk_token_id]
                self._cache[key] = self._table[ids].mean(axis=0).astype(np.float32)
            out.append(self._cache[key])
        return np.stack(out) if out else np.zeros((0, self.dim), np.float32)

    def contextual(self, words: list[str]) -> np.ndarray:
        from tgt_dataset.text.encoder import encode_word_lists

        if not words:
            return np.zeros((0, self.dim), np.float32)
        return np.asarray(encode_word_lists([list(words)], self.enc)[0], np.float32)


# -- the networks --------------------------------------------------------------------------------------------
def _nets():
    """The torch modules, defined on first use (importing this module does not import torch)."""
    import torch
    from torch import nn

    class YoonNet(nn.Module):
        """Encoder: bidirectional GRU over word vectors, the two directions summed. Decoder: per frame, Bahdanau
        attention over the encoder outputs from the last layer's state; [previous pose, context] -> linear,
        batch norm, ReLU -> GRU -> linear to the pose."""

        def __init__(self, word_dim: int, s: YoonSettings):
            super().__init__()
            self.s = s
            self.encoder = nn.GRU(word_dim, s.hidden, s.layers, dropout=s.dropout, bidirectional=True)
            self.attn = nn.Linear(2 * s.hidden, s.hidden)
            self.v = nn.Parameter(torch.randn(s.hidden) / math.sqrt(s.hidden))
            self.pre = nn.Sequential(nn.Linear(POSE_DIM + s.hidden, s.hidden), nn.BatchNorm1d(s.hidden),
                                     nn.ReLU())
            self.decoder = nn.GRU(s.hidden, s.hidden, s.layers, dropout=s.dropout)
            self.out = nn.Linear(s.hidden, POSE_DIM)

        def encode(self, words, lengths):
            """words (W, B, d) padded, lengths (B,) -> outputs (W, B, H), mask (B, W), decoder state."""
            packed = nn.utils.rnn.pack_padded_sequence(words, lengths.cpu(), enforce_sorted=False)
            out, h = self.encoder(packed)
            out, _ = nn.utils.rnn.pad_packed_sequence(out, total_length=words.shape[0])
            out = out[..., : self.s.hidden] + out[..., self.s.hidden:]
            mask = torch.arange(words.shape[0])[None, :] < lengths[:, None]
            return out, mask, h[: self.s.layers].contiguous()

        def step(self, pose, hidden, enc, mask):
            q = hidden[-1].unsqueeze(0).expand(enc.shape[0], -1, -1)  # (W, B, H)
            energy = torch.tanh(self.attn(torch.cat([q, enc], 2))) @ self.v  # (W, B)
            energy = energy.transpose(0, 1).masked_fill(~mask, -1e9)
            weights = torch.softmax(energy, dim=1)  # (B, W)
            context = torch.einsum("bw,wbh->bh", weights, enc)
            x = self.pre(torch.cat([pose, context], 1)).unsqueeze(0)
            y, hidden = self.decoder(x, hidden)
            return self.out(y.squeeze(0)), hidden

        def forward(self, words, lengths, seed, n_frames: int):
            """seed (B, n_pre, D): the first frames given; -> (B, n_frames, D), the seed frames copied."""
            enc, mask, hidden = self.encode(words, lengths)
            outs = [seed[:, 0]]
            pose = seed[:, 0]
            for t in range(1, n_frames):
                y, hidden = self.step(pose, hidden, enc, mask)
                outs.append(y)
                pose = seed[:, t] if t < seed.shape[1] else y
            return torch.stack(outs, 1)

    class GesticulatorNet(nn.Module):
        """Per speech frame: [audio, text] -> 2 * frame_dim -> frame_dim (tanh, dropout); the context window's
        encodings flattened -> full_speech_enc_dim; -> first_l_sz, FiLM-conditioned on the previous poses
        (h * (1 + alpha) + beta, alpha and beta a linear function of them, initialised to zero); -> pose
        (linear, tanh, dropout, linear)."""

        def __init__(self, in_dim: int, s: GesticulatorSettings):
            super().__init__()
            self.s = s
            act = nn.Tanh
            ctx = s.past_context + s.future_context
            self.encode_speech = nn.Sequential(
                nn.Linear(in_dim, 2 * s.speech_enc_frame_dim), act(), nn.Dropout(s.dropout),
                nn.Linear(2 * s.speech_enc_frame_dim, s.speech_enc_frame_dim), act(), nn.Dropout(s.dropout))
            self.reduce = nn.Sequential(nn.Linear(ctx * s.speech_enc_frame_dim, s.full_speech_enc_dim), act(),
                                        nn.Dropout(s.dropout))
            self.first = nn.Sequential(nn.Linear(s.full_speech_enc_dim, s.first_l_sz), act(), nn.Dropout(s.dropout))
            self.cond = nn.Sequential(nn.Linear(POSE_DIM * s.n_prev_poses, 2 * s.first_l_sz), act(),
                                      nn.Dropout(min(0.9, s.dropout * s.dropout_multiplier)))
            self.head = nn.Sequential(nn.Linear(s.first_l_sz, POSE_DIM), nn.Tanh(), nn.Dropout(s.dropout),
                                      nn.Linear(POSE_DIM, POSE_DIM))
            for m in (self.first, self.reduce, self.head):
                for layer in m:
                    if isinstance(layer, nn.Linear):  # He initialisation, zero bias (the release's)
                        nn.init.normal_(layer.weight, 0.0, math.sqrt(2.0 / (layer.in_features * layer.out_features)))
                        nn.init.zeros_(layer.bias)
            for layer in self.cond:
                if isinstance(layer, nn.Linear):
                    nn.init.zeros_(layer.weight)
                    nn.init.zeros_(layer.bias)

        def forward(self, feats, condition: bool, motion=None, teacher_period: int = 0):
            """feats (B, past + T + future, F) -> (B, T, D); motion (B, T, D): the truth for teacher forcing."""
            s = self.s
            B, L, _ = feats.shape
            ctx = s.past_context + s.future_context
            T = L - ctx
            enc = self.encode_speech(feats)  # (B, L, frame_dim)
            # the speech path does not depend on the poses: every frame's context window in one product
            # (frame k's window: the frames k .. k + ctx - 1 of the padded input, in time order)
            windows = enc.unfold(1, ctx, 1)[:, :T].transpose(2, 3).flatten(2)  # (B, T, ctx * frame_dim)
            hs = self.first(self.reduce(windows))  # (B, T, first_l_sz)
            if not condition:
                return self.head(hs)
            prev = [torch.zeros(B, POSE_DIM)] * s.n_prev_poses  # the mean pose (z-scored: zero)
            outs = []
            for k in range(T):
                h = hs[:, k]
                if condition:
                    alpha, beta = self.cond(torch.cat(prev[::-1], 1)).split(s.first_l_sz, 1)
                    h = h * (alpha + 1) + beta
                y = self.head(h)
                outs.append(y)
                if motion is not None and teacher_period and k % teacher_period < 2:
                    prev = prev[1:] + [motion[:, k]]
                else:
                    prev = prev[1:] + [y]
            return torch.stack(outs, 1)

    return YoonNet, GesticulatorNet


# -- training data -------------------------------------------------------------------------------------------
@dataclass
class Clip:
    """One training or generation clip: bone directions (z-scored later), its words in clip time, its audio."""

    id: str
    directions: np.ndarray | None  # (T, 36); None at generation
    words: list
    audio: np.ndarray | None
    sample_rate: int
    n_frames: int


def window_words(words, t0: float, t1: float) -> list:
    return [w for w in words if w.end > t0 and w.start < t1]


def _finite_windows(x: np.ndarray, length: int, stride: int) -> list[int]:
    ok = np.isfinite(x).all(axis=1)
    return [s for s in range(0, len(x) - length + 1, stride) if ok[s:s + length].all()]


class Baseline:
    """A trained baseline: its network, settings, normalisation and text encoder; `motion()` generates."""

    def __init__(self, name: str, settings, net, meta: dict, words: WordVectors):
        self.name, self.s, self.net, self.meta, self.words = name, settings, net, meta, words
        self.fps = float(meta["fps"])
        self.mean = np.asarray(meta["pose_mean"], np.float32)
        self.sd = np.asarray(meta["pose_sd"], np.float32)
        self.lengths = np.asarray(meta["bone_lengths"], np.float64)
        self.feat_mean = np.asarray(meta.get("feature_mean", []), np.float32)
        self.feat_sd = np.asarray(meta.get("feature_sd", []), np.float32)

    # features
    def gesticulator_features(self, clip: Clip, pad: tuple[int, int] = (0, 0)) -> np.ndarray:
        """(pad[0] + n_frames + pad[1], F) z-scored features; the padding frames are silence."""
        n = clip.n_frames + pad[0] + pad[1]
        audio = clip.audio if clip.audio is not None else np.zeros(1, np.float32)
        shift = pad[0] / self.fps
        a = np.concatenate([np.zeros(int(round(shift * clip.sample_rate)), np.float32), audio])
        mel = log_mel(a, clip.sample_rate, self.fps, n, self.s.n_mels)
        from tgt_dataset.records import WordTiming

        words = [WordTiming(w.text, w.start + shift, w.end + shift) for w in clip.words]
        text = text_frames(words, self.words.contextual([w.text for w in clip.words]), self.fps, n)
        f = np.concatenate([mel, text], axis=1)
        if len(self.feat_mean):
            f = (f - self.feat_mean) / self.feat_sd
        return f.astype(np.float32)

    def yoon_words(self, words) -> np.ndarray:
        v = self.words.static([w.text for w in words])
        return v if len(v) else np.zeros((1, self.words.dim), np.float32)  # silence: one zero vector

    # generation
    def motion(self, audio, sample_rate: int, words, duration: float) -> np.ndarray:
        """(round(duration * fps), 13, 3) canonical positions, root-relative metres."""
        import torch

        n = max(2, int(round(float(duration) * self.fps)))
        clip = Clip("", None, list(words), None if audio is None else np.asarray(audio, np.float32),
                    int(sample_rate or 16000), n)
        self.net.eval()
        with torch.no_grad():
            z = self._yoon(clip) if self.name == "yoon2019" else self._gesticulator(clip)
        return positions_from(z * self.sd + self.mean, self.lengths)

    def _yoon(self, clip: Clip) -> np.ndarray:
        import torch

        s = self.s
        step = s.n_poses - s.n_pre_poses
        out = np.zeros((clip.n_frames, POSE_DIM), np.float32)
        seed = np.zeros((s.n_pre_poses, POSE_DIM), np.float32)  # the mean pose, as the release starts
        start = 0
        while True:
            t0, t1 = start / self.fps, (start + s.n_poses) / self.fps
            w = torch.from_numpy(self.yoon_words(window_words(clip.words, t0, t1)))[:, None]
            y = self.net(w, torch.tensor([len(w)]), torch.from_numpy(seed)[None], s.n_poses)[0].numpy()
            if start == 0:
                out[: min(s.n_poses, clip.n_frames)] = y[: clip.n_frames]
            else:  # the seed frames overlap the previous window: blend them in linearly
                k = np.linspace(0, 1, s.n_pre_poses)[:, None]
                end = min(start + s.n_pre_poses, clip.n_frames)
                out[start:end] = ((1 - k) * out[start:start + s.n_pre_poses] + k * y[: s.n_pre_poses])[: end - start]
                stop = min(start + s.n_poses, clip.n_frames)
                if stop > end:
                    out[end:stop] = y[s.n_pre_poses: s.n_pre_poses + stop - end]
            if start + s.n_poses >= clip.n_frames:
                return out
            seed = y[-s.n_pre_poses:]
            start += step

    def _gesticulator(self, clip: Clip) -> np.ndarray:
        import torch

        s = self.s
        f = self.gesticulator_features(clip, (s.past_context, s.future_context))
        return self.net(torch.from_numpy(f)[None], condition=True)[0].numpy()


# -- train ---------------------------------------------------------------------------------------------------
def settings_class(name: str):
    if name not in NAMES:
        raise TgtError(f"unknown baseline {name!r}; expected {' or '.join(NAMES)}")
    return YoonSettings if name == "yoon2019" else GesticulatorSettings


def train(name: str, clips: list[Clip], settings, words: WordVectors, fps: float, lengths: np.ndarray, seed: int,
          progress: bool = True) -> tuple[Baseline, list[float]]:
    """Fit the baseline on the clips (their directions at `fps`); -> (the trained Baseline, loss per epoch)."""
    import torch
    from tqdm import tqdm

    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    allz = np.concatenate([c.directions for c in clips])
    mean = np.nanmean(allz, axis=0).astype(np.float32)
    sd = np.maximum(np.nanstd(allz, axis=0), 1e-3).astype(np.float32)
    meta = {"name": name, "fps": fps, "pose_mean": mean.tolist(), "pose_sd": sd.tolist(),
            "bone_lengths": np.asarray(lengths).tolist(), "word_dim": words.dim}
    YoonNet, GesticulatorNet = _nets()
    s = settings
    if name == "yoon2019":
        net = YoonNet(words.dim, s)
        model = Baseline(name, s, net, meta, words)
        samples = []
        for c in clips:
            z = (c.directions - mean) / sd
            for st in _finite_windows(z, s.n_poses, s.stride):
                ww = window_words(c.words, st / fps, (st + s.n_poses) / fps)
                samples.append((model.yoon_words(ww), z[st:st + s.n_poses].astype(np.float32)))
    else:
        span = s.past_context + s.sequence_length + s.future_context
        feats = []
        for c in clips:  # features of the whole clip, padded with silence so every frame has its context
            feats.append(Baseline(name, s, None, meta, words).gesticulator_features(c, (s.past_context,
                                                                                        s.future_context)))
        cat = np.concatenate(feats)
        meta["feature_mean"] = cat.mean(axis=0).tolist()
        meta["feature_sd"] = np.maximum(cat.std(axis=0), 1e-3).tolist()
        fm, fs = np.asarray(meta["feature_mean"], np.float32), np.asarray(meta["feature_sd"], np.float32)
        net = GesticulatorNet(cat.shape[1], s)
        model = Baseline(name, s, net, meta, words)
        samples = []
        for c, f in zip(clips, feats):
            z = (c.directions - mean) / sd
            f = (f - fm) / fs
            for st in _finite_windows(z, s.sequence_length, max(1, s.sequence_length // 4)):
                samples.append((f[st:st + span], z[st:st + s.sequence_length].astype(np.float32)))
    if not samples:
        raise TgtError(f"train baseline {name}: no training window: every clip is shorter than "
                       f"{s.n_poses if name == 'yoon2019' else s.sequence_length} frames at {fps:g} fps or misses "
                       "joints there")
    opt = torch.optim.Adam(net.parameters(), lr=s.lr)
    losses = []
    bar = tqdm(range(s.epochs), desc=f"train {name}", unit="epoch", disable=not progress)
    for epoch in bar:
        net.train()
        order = rng.permutation(len(samples))
        total, n = 0.0, 0
        for b in range(0, len(order), s.batch_size):
            batch = [samples[i] for i in order[b:b + s.batch_size]]
            if len(batch) < 2:  # batch norm needs two samples
                continue
            target = torch.from_numpy(np.stack([x[1] for x in batch]))
            if name == "yoon2019":
                lens = torch.tensor([len(x[0]) for x in batch])
                w = torch.zeros(int(lens.max()), len(batch), words.dim)
                for i, x in enumerate(batch):
                    w[: len(x[0]), i] = torch.from_numpy(x[0])
                y = net(w, lens, target[:, : s.n_pre_poses], s.n_poses)
                l1 = torch.nn.functional.l1_loss(y, target)
                cont = (y[:, 1:] - y[:, :-1]).abs().sum() / y.numel()
                var = -torch.linalg.vector_norm(y, 2, dim=1).sum() / y.numel()
                loss = s.l1_weight * l1 + s.cont_weight * cont + s.var_weight * var
            else:
                feats_b = torch.from_numpy(np.stack([x[0] for x in batch]))
                auto = epoch >= s.n_epochs_with_no_autoregression
                y = net(feats_b, condition=auto, motion=target, teacher_period=s.teacher_period)
                mse = torch.nn.functional.mse_loss(y, target)
                vel = torch.nn.functional.mse_loss(y[:, 1:] - y[:, :-1], target[:, 1:] - target[:, :-1])
                loss = mse + s.vel_coef * vel
            opt.zero_grad()
            loss.backward()
            if name == "yoon2019":
                torch.nn.utils.clip_grad_norm_(net.parameters(), 5.0)  # the release's
            opt.step()
            total += float(loss.detach()) * len(batch)
            n += len(batch)
        losses.append(total / max(n, 1))
        bar.set_postfix(loss=f"{losses[-1]:.4f}")
    model.meta["training_windows"] = len(samples)
    return model, losses


# -- save / load ---------------------------------------------------------------------------------------------
def save(model: Baseline, folder: Path) -> None:
    import torch

    torch.save(model.net.state_dict(), Path(folder) / WEIGHTS_FILE)
    meta = dict(model.meta, settings=asdict(model.s), encoder=model.words.spec)
    (Path(folder) / CONFIG_FILE).write_text(json.dumps(meta, indent=1, sort_keys=True) + "\n")


def load(folder, name: str, device: str = "cpu") -> Baseline:
    """A model folder of `tgt train baseline name=<name>`; any problem is one line naming the folder or file."""
    from tgt_dataset.artifacts import read_stage
    from tgt_dataset.input_guard import read_json
    from tgt_dataset.model_files import load_weights

    if not folder:
        raise TgtError(f"system {name}: no model folder set (baselines.{name}=<folder of `tgt train baseline "
                       f"name={name}`>)")
    p = Path(folder)
    if not p.is_dir():
        raise TgtError(f"system {name}: no model folder {p} (train one with `tgt train baseline name={name}`, or set "
                       f"baselines.{name}=<folder>)")
    try:
        stage = read_stage(p).get("stage")
    except (OSError, ValueError, TgtError):
        stage = None
    if stage != STAGE:
        raise InputError(p, f"not a `tgt train baseline` model folder (its _stage.json says stage {stage!r})")
    meta = read_json(p / CONFIG_FILE, what="a baseline's config (a JSON object)")
    if not isinstance(meta, dict) or meta.get("name") != name:
        got = meta.get("name") if isinstance(meta, dict) else None
        raise InputError(p / CONFIG_FILE, f"a model of {got!r}, not of {name!r}")
    try:
        cls = settings_class(name)
        known = {f.name for f in fields(cls)}
        settings = cls(**{k: v for k, v in meta["settings"].items() if k in known})
        fps = float(meta["fps"])
        for key in ("pose_mean", "pose_sd"):
            if len(meta[key]) != POSE_DIM:
                raise ValueError(f"{key} has {len(meta[key])} values, expected {POSE_DIM}")
        if len(meta["bone_lengths"]) != len(CHILDREN):
            raise ValueError(f"bone_lengths has {len(meta['bone_lengths'])} values, expected {len(CHILDREN)}")
    except (KeyError, TypeError, ValueError) as e:
        raise InputError(p / CONFIG_FILE, f"not a baseline config: {type(e).__name__} {e}") from None
    if not fps > 0:
        raise InputError(p / CONFIG_FILE, f"fps {fps} is not a frame rate")
    words = WordVectors(meta.get("encoder"), device)
    if words.dim != int(meta.get("word_dim", -1)):
        raise InputError(p / CONFIG_FILE, f"trained with {meta.get('word_dim')}-d word vectors; its encoder "
                         f"{meta.get('encoder')!r} gives {words.dim}")
    YoonNet, GesticulatorNet = _nets()
    if name == "yoon2019":
        net = YoonNet(words.dim, settings)
    else:
        net = GesticulatorNet(len(meta.get("feature_mean", [])), settings)
    state = load_weights(p / WEIGHTS_FILE, f"{name} model")
    try:
        net.load_state_dict(state)
    except (RuntimeError, TypeError, AttributeError) as e:
        raise InputError(p / WEIGHTS_FILE, f"weights do not fit the {name} network of its config.json "
                         f"({str(e).splitlines()[0][:200]})") from None
    net.eval()
    return Baseline(name, settings, net, meta, words)


@dataclass(frozen=True, kw_only=True)
class BaselineFolders:
    """`baselines.<name>=<folder>` of `tgt eval motion` and `tgt study export`: each baseline's model folder."""

    yoon2019: str | None = None
    gesticulator: str | None = None


def motion_at(model: Baseline, fps: float, audio, sample_rate: int, words, duration: float) -> np.ndarray:
    """The baseline's motion for one speech at `fps` (resampled when the model was trained at another rate)."""
    m = model.motion(audio, sample_rate, words, duration)
    if abs(model.fps - float(fps)) < 1e-6:
        return m
    from tgt_dataset.timeseries import resample_rate

    return resample_rate(np.asarray(m, np.float64), model.fps, float(fps)).astype(np.float32)


def folder_of(folders: BaselineFolders, name: str, work) -> str:
    """The model folder of baseline `name`: the one set, else the workspace's (<work>/models/baselines/<name>)."""
    from tgt_dataset.workspace import work_dir

    return str(getattr(folders, name) or f"{work_dir(work, 'baselines')}/{name}")


def load_systems(names, folders: BaselineFolders, work) -> dict[str, Baseline]:
    """{name: loaded baseline} for the baselines among `names` (their folders from `folders`, else the workspace)."""
    return {n: load(folder_of(folders, n, work), n) for n in names if n in NAMES}
