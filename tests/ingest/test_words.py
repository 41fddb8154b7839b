import json

import pytest

from tgt_dataset.errors import InputError
from tgt_dataset.ingest.textgrid import read_textgrid, textgrid_words
from tgt_dataset.ingest.words import (detect_format, find_word_files, gentle_words, google_stt_words,
                                      place_unaligned, read_word_file, split_at_pauses)
from tgt_dataset.records import WordTiming

LONG = '''File type = "ooTextFile"
Object class = "TextGrid"

xmin = 0
xmax = 2.5
tiers? <exists>
size = 2
item []:
    item [1]:
        class = "IntervalTier"
        name = "words"
        xmin = 0
        xmax = 2.5
        intervals: size = 4
        intervals [1]:
            xmin = 0
            xmax = 0.5
            text = ""
        intervals [2]:
            xmin = 0.5
            xmax = 1.25
            text = "say ""hi"""
        intervals [3]:
            xmin = 1.25
            xmax = 2
            text = "104"
        intervals [4]:
            xmin = 2
            xmax = 2.5
            text = "sil"
    item [2]:
        class = "TextTier"
        name = "tones"
        xmin = 0
        xmax = 2.5
        points: size = 1
        points [1]:
            number = 1.0
            mark = "H*"
'''
SHORT = '''File type = "ooTextFile"
Object class = "TextGrid"

0
2.5
<exists>
2
"IntervalTier"
"words"
0
2.5
4
0
0.5
""
0.5
1.25
"say ""hi"""
1.25
2
"104"
2
2.5
"sil"
"TextTier"
"tones"
0
2.5
1
1.0
"H*"
'''


@pytest.mark.parametrize("text", [LONG, SHORT], ids=["long", "short"])
@pytest.mark.parametrize("encoding, newline", [("utf-8", "\n"), ("utf-8", "\r\n"), ("utf-16", "\r\n"),
                                               ("utf-8-sig", "\n")])
def test_textgrid_formats_line_ends_and_encodings(tmp_path, text, encoding, newline):
    f = tmp_path / "x.TextGrid"
    f.write_bytes(text.replace("\n", newline).encode(encoding))  # Python's utf-16 writes a BOM
    tg = read_textgrid(f)
    assert [t.name for t in tg.tiers] == ["words", "tones"] and tg.tiers[1].items == ((1.0, "H*"),)
    words, a, b = textgrid_words(f)
    assert words == [WordTiming('say "hi"', 0.5, 1.25), WordTiming("104", 1.25, 2.0)] and (a, b) == (0.0, 2.5)


def test_textgrid_errors_name_the_file(tmp_path):
    f = tmp_path / "bad.TextGrid"
    f.write_text(SHORT.replace('"IntervalTier"', '"PointTier"', 1))
    with pytest.raises(InputError, match="bad.TextGrid.*unknown tier class"):
        read_textgrid(f)
    f.write_text(SHORT.split('"say')[0])
    with pytest.raises(InputError, match="file ends where"):
        read_textgrid(f)
    f.write_text("hello")
    with pytest.raises(InputError, match="not a TextGrid"):
        read_textgrid(f)


def test_textgrid_tier_choice(tmp_path):
    f = tmp_path / "p.TextGrid"
    f.write_text(SHORT.replace('"words"', '"phones"'))
    words, _, _ = textgrid_words(f)  # the only interval tier
    assert len(words) == 2
    with pytest.raises(InputError, match="no interval tier named 'words'.*'phones'"):
        textgrid_words(f, "words")


def test_real_textgrids(real):
    d = real / "word_timings" / "textgrid"
    expect = {"bobby_words": ["BOBBY", "RIPPED", "THE", "LEDGER"], "mary": ["mary", "rolled", "the", "barrel"],
              "damon_set_test": ["damon", "fried", "the", "omelet"]}
    for stem, texts in expect.items():
        wf = read_word_file(d / f"{stem}.TextGrid")
        assert [w.text for w in wf.words] == texts
        assert all(0 <= w.start < w.end <= wf.end for w in wf.words)
    mary = read_word_file(d / "mary.TextGrid")  # short format with CRLF
    assert mary.end == pytest.approx(1.869687)
    assert len(read_word_file(d / "bobby_phones.TextGrid").words) == 13
    # the same file in UTF-16 with a BOM, as Praat writes non-ASCII text
    assert len(find_word_files(d)) == 4


def test_real_textgrid_utf16(real, tmp_path):
    src = (real / "word_timings" / "textgrid" / "mary.TextGrid").read_bytes().decode("utf-8")
    f = tmp_path / "mary16.TextGrid"
    f.write_bytes(src.encode("utf-16"))
    assert [w.text for w in read_word_file(f).words] == ["mary", "rolled", "the", "barrel"]


def test_gentle_not_found_words_are_kept_with_interpolated_times(tmp_path):
    obj = {"transcript": "a b c d e", "words": [
        {"word": "a", "case": "success", "start": 1.0, "end": 1.2, "alignedWord": "a"},
        {"word": "b", "case": "not-found-in-audio"},
        {"word": "c", "case": "not-found-in-audio"},
        {"word": "d", "case": "success", "start": 2.0, "end": 2.5, "alignedWord": "d"},
        {"word": "e", "case": "not-found-in-audio"}]}
    f = tmp_path / "g.json"
    f.write_text(json.dumps(obj))
    assert detect_format(f) == "gentle"
    wf = gentle_words(f)
    assert [w.text for w in wf.words] == list("abcde") and wf.unaligned == 3
    assert wf.words[1] == WordTiming("b", 1.2, 1.6) and wf.words[2] == WordTiming("c", 1.6, 2.0)
    assert wf.words[4] == WordTiming("e", 2.5, 2.5) and "not found in audio" in wf.notes[0]


def test_place_unaligned_leading_words():
    out = place_unaligned([("x", None, None), ("y", 1.0, 2.0)], lo=0.0)
    assert out == [WordTiming("x", 0.0, 1.0), WordTiming("y", 1.0, 2.0)]


def test_real_gentle(real):
    files = find_word_files(real / "word_timings" / "gentle", (".json",))
    assert len(files) == 300
    total = unaligned = 0
    for f in files:
        wf = read_word_file(f)
        total += len(wf.words)
        unaligned += wf.unaligned
        assert all(b.start >= a.start - 1e-9 for a, b in zip(wf.words, wf.words[1:]))
    assert (total, unaligned) == (1681, 321)


def test_google_stt_strings_protobuf_and_diarization(tmp_path):
    obj = {"results": [
        {"alternatives": [{"transcript": "hello world", "words": [
            {"startTime": "0.400s", "endTime": "0.700s", "word": "hello"},
            {"startTime": "0.700s", "endTime": "1s", "word": "world"}]}, {"transcript": "yellow"}]},
        {"alternatives": [{"words": [{"start_time": {"seconds": 26, "nanos": 500000000}, "end_time": "27s",
                                      "word": "again"}]}]}]}
    f = tmp_path / "stt.json"
    f.write_text(json.dumps(obj))
    assert detect_format(f) == "google_stt"
    assert google_stt_words(f).words == (WordTiming("hello", 0.4, 0.7), WordTiming("world", 0.7, 1.0),
                                         WordTiming("again", 26.5, 27.0))
    tagged = [{"startTime": w["startTime"], "endTime": w["endTime"], "word": w["word"], "speakerTag": 1}
              for w in obj["results"][0]["alternatives"][0]["words"]]
    dia = {"results": [obj["results"][0], {"alternatives": [{"words": tagged}]}]}
    f.write_text(json.dumps(dia))
    assert [w.text for w in read_word_file(f).words] == ["hello", "world"]  # not repeated


def test_yoon_frame_lists_and_seconds_lists(tmp_path):
    f = tmp_path / "w.json"
    f.write_text(json.dumps([["hi", 25, 50], ["there", 50, 75]]))
    assert read_word_file(f, fps=25).words == (WordTiming("hi", 1.0, 2.0), WordTiming("there", 2.0, 3.0))
    f.write_text(json.dumps([["hi", 1.0, 2.0]]))
    assert read_word_file(f).words == (WordTiming("hi", 1.0, 2.0),)
    assert read_word_file(f, unit="frames", fps=10).words == (WordTiming("hi", 0.1, 0.2),)


def test_project_words_and_bad_word(tmp_path):
    f = tmp_path / "w.json"
    f.write_text(json.dumps({"words": [{"word": "a", "start": 0.1, "end": 0.3}], "duration": 2.0}))
    wf = read_word_file(f)
    assert wf.words == (WordTiming("a", 0.1, 0.3),) and wf.end == 2.0
    f.write_text(json.dumps({"words": [{"word": "a", "start": 0.5, "end": 0.3}]}))
    with pytest.raises(InputError, match=r"words\[0\]"):
        read_word_file(f)


def test_split_at_pauses():
    w = [WordTiming("a", 0, 1), WordTiming("b", 1.1, 2), WordTiming("c", 3, 4)]
    assert [[x.text for x in g] for g in split_at_pauses(w, 0.5)] == [["a", "b"], ["c"]]


# -- hostile input (issue 14): bad spans, binary files, huge files, huge values ----------------------------
def test_textgrid_whose_xmax_is_below_xmin_is_refused(tmp_path):
    f = tmp_path / "back.TextGrid"
    f.write_text(SHORT.replace("\n0\n2.5\n<exists>", "\n3\n2.5\n<exists>", 1))
    with pytest.raises(InputError, match=r"back.TextGrid.*xmax 2.5 is below xmin 3"):
        read_textgrid(f)
    f.write_text(LONG.replace("xmin = 0\nxmax = 2.5\ntiers?", "xmin = 0\nxmax = -1\ntiers?"))
    with pytest.raises(InputError, match="xmax -1.0 is below xmin 0.0"):
        textgrid_words(f)
    f.write_text(SHORT.replace('"words"\n0\n2.5', '"words"\n2.5\n0', 1))  # a tier's span backwards
    with pytest.raises(InputError, match="tier 'words'.*xmax 0.0 is below xmin 2.5"):
        read_textgrid(f)


@pytest.mark.parametrize("name", ["x.TextGrid", "g.json"])
def test_binary_word_files_are_refused_from_the_first_kb(tmp_path, name):
    import tracemalloc

    f = tmp_path / name
    with open(f, "wb") as fh:
        fh.truncate(40 * 2**20)  # 40 MB of NUL bytes, sparse
    tracemalloc.start()
    try:
        with pytest.raises(InputError, match="binary data") as e:
            read_word_file(f)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert len(str(e.value)) < 200 + len(str(f)) and "\x00" not in str(e.value)
    assert peak < 4 * 2**20


def test_oversized_word_files_are_refused_unread(tmp_path):
    f = tmp_path / "big.json"
    with open(f, "wb") as fh:
        fh.write(b'{"words": [')
        fh.truncate(5 * 2**30)  # 5 GB (sparse): above the cap of word-timing JSON
    with pytest.raises(InputError, match="larger than any word-timing JSON file"):
        read_word_file(f)


def test_huge_values_are_quoted_in_part_only(tmp_path):
    f = tmp_path / "g.json"
    f.write_text(json.dumps({"transcript": "x", "words": [{"word": "a", "case": "success", "start": "9" * 50_000 + "x",
                                                            "end": 1}]}))
    with pytest.raises(InputError, match="expected a time") as e:
        read_word_file(f)
    assert len(str(e.value)) < 300 + len(str(f))
    t = tmp_path / "t.TextGrid"
    t.write_text(SHORT.replace('"IntervalTier"', '"' + "Q" * 50_000 + '"', 1))
    with pytest.raises(InputError, match="unknown tier class") as e:
        read_textgrid(t)
    assert len(str(e.value)) < 300 + len(str(t))


def test_json_that_is_not_json_is_refused_before_parsing(tmp_path):
    f = tmp_path / "g.json"
    f.write_text("<html><body>404 Not Found</body></html>" + " " * 10_000)
    with pytest.raises(InputError, match=r"g.json: not a word-timing JSON file; it starts '<html>"):
        read_word_file(f)


def test_ingest_report_escapes_what_came_from_files():
    from tgt_dataset.ingest.report import report_markdown

    rows = [{"segment": "", "video": "v<b>1", "kept": False, "reasons": [], "flags": [], "notes": [], "frames": 0,
             "words": 0, "stats": "{}", "sources": [], "error": "x.json: not JSON; it starts '<script>alert(1)'"},
            {"segment": "s|1", "video": "v", "kept": True, "reasons": [], "flags": ["too_small: 3 <img src=x>"],
             "notes": ["word <script> | cell"], "frames": 3, "words": 1, "stats": "{}", "sources": [], "error": ""}]
    md = report_markdown(rows, source="gentle", input_path="in<put>", reject=False, cleaned=False)
    assert "<script>" not in md and "<img" not in md and "<b>" not in md and "<put>" not in md
    assert "&lt;script&gt;" in md
    row = next(ln for ln in md.splitlines() if ln.startswith("| s"))
    assert row.count("|") - row.count("\\|") == 7  # the cells' `|` do not add columns


def test_the_size_cap_can_be_raised_from_the_environment(tmp_path, monkeypatch):
    from tgt_dataset.input_guard import CAPS, cap, check_size

    f = tmp_path / "big.json"
    with open(f, "wb") as fh:
        fh.write(b'{"words": []}')
        fh.truncate(CAPS["words_json"] + 1)
    with pytest.raises(InputError, match="TGT_MAX_INPUT_MB"):  # the message says how to raise the cap
        check_size(f, "words_json")
    monkeypatch.setenv("TGT_MAX_INPUT_MB", str(CAPS["words_json"] // 2**20 + 1))
    assert cap("words_json") == CAPS["words_json"] + 2**20 and cap("pickle") == CAPS["pickle"]  # raises only
    assert check_size(f, "words_json") == CAPS["words_json"] + 1
