"""Words in, token windows through a model, one vector per word out.

A text is split into words (`split_words`); each distinct word is tokenised on its own (`token_ids_by_word`,
which for WordPiece is what the tokenizer does inside a text); a text too long for the model is cut into
consecutive word ranges that fit its token budget (`chunk_words`); chunks of similar length are padded into
batches with [CLS]/[SEP] and a word index per token (`build_inputs`); and the model's per-token outputs are
pooled back to words as the mean over each word's sub-tokens (`pool_by_word`). `run_word_batches` does all
of it for any per-token function; `pooled_layers` (encoder hidden states) and `model_word_logits`
(token-classification logits) are the two functions the project runs through it."""

from __future__ import annotations

import re

import numpy as np

from ..errors import TgtError

_WORD_RE = re.compile(r"[\w]+(?:['’][\w]+)*|[^\w\s]")


def split_words(text: str) -> list[str]:
    """Words of a free text, punctuation dropped ("It's a big, round ball." -> It's a big round ball)."""
    return [w for w in _WORD_RE.findall(text) if re.search(r"\w", w)]


def token_ids_by_word(tokenizer, words) -> dict[str, list[int]]:
    """Sub-token ids of each distinct word, tokenised on its own (for WordPiece that is exactly what the
    tokenizer does inside a text: it splits on spaces and punctuation first). A word the tokenizer drops
    entirely becomes [UNK], so every word keeps at least one token."""
    uniq = sorted(set(words))
    if not uniq:
        return {}
    ids = tokenizer(uniq, add_special_tokens=False)["input_ids"]
    return {w: (t if t else [tokenizer.unk_token_id]) for w, t in zip(uniq, ids)}


def word_token_ids(tokenizer, words: list[str]) -> list[list[int]]:
    """Sub-token ids per word of one text (see token_ids_by_word)."""
    table = token_ids_by_word(tokenizer, words)
    return [table[w] for w in words]


def chunk_words(token_counts: list[int], max_tokens: int) -> list[tuple[int, int]]:
    """Split a text into consecutive word ranges [a, b) of at most max_tokens - 2 sub-tokens ([CLS]/[SEP])."""
    room = max_tokens - 2
    if room < 1:
        raise TgtError(f"max_tokens={max_tokens} leaves no room for words")
    out, start, used = [], 0, 0
    for i, n in enumerate(token_counts):
        n = min(n, room)  # an absurdly long word is truncated to the room left
        if used + n > room and i > start:
            out.append((start, i))
            start, used = i, 0
        used += n
    if start < len(token_counts) or not out:
        out.append((start, len(token_counts)))
    return out


def build_inputs(tokenizer, pieces: list[list[list[int]]], max_tokens: int) -> dict:
    """Padded tensors for texts given as per-word token id lists (each text fits max_tokens after chunking).

    word_index[b, t] is the word number of token t (-1 for [CLS], [SEP] and padding)."""
    import torch

    room = max_tokens - 2
    seqs, widx = [], []
    for words in pieces:
        ids, wi = [tokenizer.cls_token_id], [-1]
        for w, toks in enumerate(words):
            toks = toks[:room]
            ids += toks
            wi += [w] * len(toks)
        ids, wi = ids[: max_tokens - 1] + [tokenizer.sep_token_id], wi[: max_tokens - 1] + [-1]
        seqs.append(ids)
        widx.append(wi)
    t = max(len(s) for s in seqs)
    input_ids = torch.full((len(seqs), t), tokenizer.pad_token_id, dtype=torch.long)
    mask = torch.zeros((len(seqs), t), dtype=torch.long)
    word_index = torch.full((len(seqs), t), -1, dtype=torch.long)
    for b, (s, w) in enumerate(zip(seqs, widx)):
        input_ids[b, : len(s)] = torch.tensor(s)
        mask[b, : len(s)] = 1
        word_index[b, : len(w)] = torch.tensor(w)
    return {"input_ids": input_ids, "attention_mask": mask, "token_type_ids": torch.zeros_like(input_ids),
            "word_index": word_index}


def pool_by_word(x, word_index, n_words: int):
    """Mean of token vectors per word: x (B, T, D), word_index (B, T) with -1 for non-word tokens
    -> (B, n_words, D); a word with no token gets zeros. Differentiable (used inside the models too)."""
    import torch

    onehot = (word_index.unsqueeze(1) == torch.arange(n_words, device=x.device).view(1, -1, 1)).to(x.dtype)
    counts = onehot.sum(-1, keepdim=True).clamp(min=1)
    return onehot @ x / counts


def run_word_batches(tokenizer, texts: list[list[str]], max_tokens: int, fn, dim: int, batch_size: int = 32,
                     device: str = "cpu", progress: bool = False, desc: str = "encoding") -> list[np.ndarray]:
    """Apply `fn(inputs, word_index, n_words) -> (B, n_words, dim)` to texts of words, batched, and collect
    a (n_words, dim) float32 array per text. Texts longer than max_tokens are cut into consecutive chunks
    that are run separately; batches group chunks of similar length to save padding."""
    import torch
    from tqdm.auto import tqdm

    table = token_ids_by_word(tokenizer, (w for words in texts for w in words))
    jobs = []  # (text index, word start, word end, per-word token ids)
    for ti, words in enumerate(texts):
        toks = [table[w] for w in words]
        for a, b in chunk_words([len(t) for t in toks], max_tokens) if toks else []:
            jobs.append((ti, a, b, toks[a:b]))
    out = [np.zeros((len(w), dim), np.float32) for w in texts]
    order = sorted(range(len(jobs)), key=lambda j: sum(len(t) for t in jobs[j][3]))
    batches = [order[i:i + batch_size] for i in range(0, len(order), batch_size)]
    with torch.inference_mode():
        for batch in tqdm(batches, desc=desc, unit="batch", disable=not progress, leave=False):
            inputs = build_inputs(tokenizer, [jobs[j][3] for j in batch], max_tokens)
            word_index = inputs.pop("word_index").to(device)
            n = max(jobs[j][2] - jobs[j][1] for j in batch)
            res = fn({k: v.to(device) for k, v in inputs.items()}, word_index, n).float().cpu().numpy()
            for row, j in enumerate(batch):
                ti, a, b, _ = jobs[j]
                out[ti][a:b] = res[row, : b - a]
    return out


def pooled_layers(bert, inputs: dict, word_index, n_words: int, layers=(-1,)):
    """(B, n_words, d * len(layers)): per-word means of the chosen hidden states (0 = the embedding layer's
    output, -1 = the last layer), concatenated in that order."""
    import torch

    if tuple(layers) == (-1,):
        states = [bert(**inputs).last_hidden_state]
    else:
        hidden = bert(**inputs, output_hidden_states=True).hidden_states
        states = [hidden[i] for i in layers]
    return torch.cat([pool_by_word(h, word_index, n_words) for h in states], dim=-1)


def model_word_logits(model, tokenizer, texts: list[list[str]], max_tokens: int = 256, batch_size: int = 32,
                      device: str = "cpu", progress: bool = False) -> list[np.ndarray]:
    """(n_words, C) word logits per text from any token-classification model (its `.logits` per token)."""
    def fn(inputs, word_index, n):
        return pool_by_word(model(**inputs).logits, word_index, n)

    limit = min(int(max_tokens), int(model.config.max_position_embeddings))
    return run_word_batches(tokenizer, texts, limit, fn, model.config.num_labels, batch_size, device,
                            progress, desc="predicting")
