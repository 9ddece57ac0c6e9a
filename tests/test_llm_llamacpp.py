"""The llama.cpp engine with the real embedded GGUF (SmolLM2-135M Q4_1, read as is) on real ieee36
prompts: constrained answers parse, repeat for a seed whatever was asked before, exclude the executed
answer when told to; and the answer grammar's exclusion, its GBNF form, the engine's config."""

from __future__ import annotations

import subprocess
import sys
import time

import numpy as np
import pytest

from magrid.config import LLMConfig
from magrid.errors import MagridInputError
from magrid.llm.backends import (
    AUTO_THREADS_MAX,
    EmbeddedBackend,
    IdleCores,
    LlamaCppBackend,
    Request,
    ResponseCache,
    auto_threads,
    default_threads,
    make_backend,
)
from magrid.llm.parse import AnswerGrammar, parse_answer
from magrid.llm.prompt import ANSWER_PREFIX, PromptBuilder
from magrid.llm.refiner import prompt_input

pytest.importorskip("llama_cpp", reason="the llamacpp engine needs llama-cpp-python (make venv)")


@pytest.fixture(scope="module")
def llama():
    """The default engine setting (the embedded model converted to Q8_0), one thread fixed: llama.cpp's
    threads spin while they wait, and two of them on two cores another process uses crawl."""
    backend = LlamaCppBackend(threads=1)
    backend.load()
    return backend


@pytest.fixture(scope="module")
def requests_36():
    """Requests of four stored poor transitions of ieee36 (an untrained agent's random actions)."""
    from magrid.llm.snapshots import collect

    collected = collect("ieee36", n=4, seed=0)
    env = collected.env
    builder = PromptBuilder(env.action_sets, env.safety, overload_threshold=env.danger_rho)
    out = []
    for snap in collected.snapshots:
        prompt = builder.build(prompt_input(snap, []))
        executed = tuple(sorted(builder.bad_action(snap.env.obs, snap.executed).items()))
        out.append((Request(prompt.text, prompt.candidate_lines, 4, seed=snap.serial), executed))
    yield out, builder.n_line
    env.close()


def sampling(llama: LlamaCppBackend, temperature: float) -> LlamaCppBackend:
    """Another engine setting on the same loaded weights."""
    other = LlamaCppBackend(temperature=temperature)
    other._llm, other._template, other._eog = llama._llm, llama._template, llama._eog
    other._grammar_tokens = llama._grammar_tokens
    return other


def test_constrained_answers_parse_and_use_valid_lines(llama, requests_36):
    requests, n_line = requests_36
    for request, _ in requests:
        completion = llama.complete(request)
        assert not completion.error, completion.error
        assert completion.text.startswith(ANSWER_PREFIX + "{")
        parsed = parse_answer(completion.text, n_line, allowed_lines=request.allowed_lines)
        assert parsed.parsed, completion.text
        assert set(parsed.changes) <= set(request.allowed_lines)
        assert completion.prompt_tokens > 500 and completion.new_tokens > 0


def test_answers_repeat_for_a_seed_whatever_was_asked_before(llama, requests_36):
    requests, n_line = requests_36
    first = [llama.complete(r).text for r, _ in requests]
    assert [llama.complete(r).text for r, _ in reversed(requests)] == first[::-1]  # cached prefixes
    fresh = LlamaCppBackend(threads=2)  # nothing cached, another thread count
    assert fresh.complete(requests[2][0]).text == first[2]
    as_is = LlamaCppBackend(threads=1, weights="as-is")  # the Q4_1 file itself: also repeatable
    once = [as_is.complete(r).text for r, _ in requests[:2]]
    assert [as_is.complete(r).text for r, _ in reversed(requests[:2])] == once[::-1]
    assert all(
        parse_answer(t, n_line, allowed_lines=r.allowed_lines).parsed
        for t, (r, _) in zip(once, requests[:2], strict=True)
    )
    hot = sampling(llama, temperature=1.0)
    seeds = [Request(r.prompt, r.allowed_lines, 4, seed=s) for r, _ in requests[:2] for s in range(6)]
    drawn = [hot.complete(r).text for r in seeds]
    assert [hot.complete(r).text for r in reversed(seeds)] == drawn[::-1]
    for request, text in zip(seeds, drawn, strict=True):
        assert parse_answer(text, n_line, allowed_lines=request.allowed_lines).parsed, text
    assert len(set(drawn)) >= 2  # the seeds draw different answers


def test_the_computed_prefix_is_reused_without_changing_the_logits(llama, requests_36):
    request = requests_36[0][0][0]
    ids = llama.tokenize(llama.chat_text(request.prompt), special=True)
    llama._tokens = []
    alone = llama._feed(ids)
    retry = llama.tokenize(llama.chat_text(request.prompt + "\n  - Also rejected: {1 : 1}"), special=True)
    llama.last = {}
    llama._feed(retry)
    assert llama.last["evaluated"] < len(retry) / 4  # only what differs was evaluated
    llama.last = {}
    again = llama._feed(ids)  # back to the first prompt, from the retry's state
    assert llama.last["evaluated"] < len(ids) / 4
    np.testing.assert_array_equal(alone, again)  # bit for bit


def test_forbid_excludes_exactly_the_executed_answer(llama, requests_36):
    requests, n_line = requests_36
    for request, _ in requests:
        answer = parse_answer(llama.complete(request).text, n_line).changes
        forbid = tuple(sorted(answer.items()))
        again = llama.complete(Request(request.prompt, request.allowed_lines, 4, request.seed, forbid=forbid))
        parsed = parse_answer(again.text, n_line, allowed_lines=request.allowed_lines)
        assert parsed.parsed and parsed.changes != answer, again.text


def test_grammar_exclusion_is_exact_and_never_a_dead_end():
    g = AnswerGrammar([3, 12], max_changes=2, forbid={(12, 1)})
    assert not g.is_complete("12 : 1}") and g.is_complete("12 : 0}") and g.is_complete("12 : 1, 3 : 0}")
    assert g.is_prefix("12 : 1") and g.is_prefix("12 : 1,")  # still completes to {12 : 1, 3 : B}
    only = AnswerGrammar([12], max_changes=1, forbid={(12, 1)})
    assert only.is_prefix("12 : ") and not only.is_prefix("12 : 1") and only.is_prefix("12 : 0")
    keep = AnswerGrammar([3, 12], max_changes=2, forbid=())  # the agents kept the topology
    assert not keep.is_prefix("}") and not keep.is_complete("}") and keep.is_complete("3 : 1}")
    assert AnswerGrammar([3, 12], 2).is_complete("}")  # no exclusion: change nothing is an answer


def test_gbnf_grammar_constrains_llama_cpp(llama, requests_36):
    from llama_cpp import LlamaGrammar

    requests, n_line = requests_36
    request = requests[1][0]
    gbnf = AnswerGrammar(request.allowed_lines, 4).to_gbnf()
    grammar = LlamaGrammar.from_string(gbnf, verbose=False)
    ids = llama.tokenize(llama.chat_text(request.prompt), special=True)
    text = llama._llm.create_completion(ids, max_tokens=48, temperature=0.0, grammar=grammar)["choices"][0][
        "text"
    ]
    llama._tokens = []  # llama.cpp's own sampler moved the state
    assert text.startswith(ANSWER_PREFIX + "{")
    assert parse_answer(text, n_line, allowed_lines=request.allowed_lines).parsed, text


def test_engines_have_their_own_identity_and_cache_keys(tmp_path, llama):
    hf = EmbeddedBackend()
    assert llama.identity()["engine"] == "llamacpp" and "engine" not in hf.identity()
    cache = ResponseCache(tmp_path)
    request = Request("Propose {line_id : new_bus_id}.", (3, 4), seed=1)
    assert cache.key(llama, request) != cache.key(hf, request)
    # an unset forbid is out of the key: answers cached before the field existed are still found
    import hashlib
    import json
    from dataclasses import asdict

    old = {k: v for k, v in asdict(request).items() if k != "forbid"}
    blob = json.dumps({"id": hf.identity(), "request": old}, sort_keys=True, default=list)
    assert cache.key(hf, request) == hashlib.sha256(blob.encode()).hexdigest()
    forbidding = Request(request.prompt, request.allowed_lines, seed=1, forbid=((3, 1),))
    assert cache.key(hf, forbidding) != cache.key(hf, request)


SPIN = "import time\nend = time.time() + 3\nwhile time.time() < end: pass"


def test_threads_follow_the_cores_other_processes_leave_idle_and_do_not_change_answers(llama, requests_36):
    assert auto_threads(2, 0.0) == 2 and auto_threads(2, 0.4) == 2 and auto_threads(2, 0.6) == 1
    assert auto_threads(2, None) == 1 and auto_threads(2, 3.0) == 1
    assert auto_threads(64, 0.0) == AUTO_THREADS_MAX
    idle = IdleCores()
    spinners = [subprocess.Popen([sys.executable, "-c", SPIN]) for _ in range(idle.cores)]
    try:
        time.sleep(1.0)
        others = idle.others_busy()  # every core taken by another process
    finally:
        for spinner in spinners:
            spinner.kill()
            spinner.wait()
    if sys.platform.startswith("linux"):
        assert others is not None and auto_threads(idle.cores, others) == 1
    requests, _ = requests_36
    chosen = sampling(llama, temperature=0.0)  # llm.threads unset: chosen per answer
    assert chosen.complete(requests[0][0]).text == llama.complete(requests[0][0]).text
    assert 1 <= chosen.last["threads"] <= AUTO_THREADS_MAX and llama.threads == 1  # a set count stays


def test_the_embedded_default_is_llama_cpp_and_transformers_stays_selectable():
    default = make_backend(LLMConfig(), cache=False)
    assert isinstance(default, LlamaCppBackend) and default.weights == "q8_0" and default.threads == 1
    assert default_threads() == 1 and make_backend(LLMConfig(threads=2), cache=False).threads == 2
    assert isinstance(make_backend(LLMConfig(engine="transformers"), cache=False), EmbeddedBackend)
    assert LlamaCppBackend(str(default.model_path)).weights == "as-is"  # a model given: read as is


def test_llama_cpp_reads_a_gguf_file_only(tmp_path):
    (tmp_path / "config.json").write_text("{}")
    with pytest.raises(MagridInputError, match=r"llamacpp engine reads a \.gguf"):
        LlamaCppBackend(str(tmp_path))


def test_best_of_n_needs_a_temperature():
    with pytest.raises(ValueError, match="temperature > 0"):
        LLMConfig(samples=4)
    assert LLMConfig(samples=4, temperature=0.7).samples == 4
