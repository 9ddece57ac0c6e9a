"""The embedded LLM's engines on the same prompts: llama.cpp against transformers (issue 14).

1. Collects ``--transitions`` poor transitions of ieee36 (:func:`magrid.llm.snapshots.collect`: an
   untrained agent's random proposals in danger, the stored twin of each state).
2. Runs the refiner's real pipeline on them with the transformers engine (the baseline: the
   Safety-LLM prompt, K = 3 tries with the failure told back) and records every request.
3. Replays those requests, in the same order, on llama.cpp: seconds per constrained answer (first
   tries, whose prompt is new but for the shared head, and retries, which share all but the failures
   told back), answers equal to transformers', and again in reverse order on a fresh model with
   another thread count: the same answer for a request whatever was asked before.
4. Prompt and generated tokens/s of each engine, measured apart (a fresh prompt; 32 tokens after it).
5. llama.cpp's own GBNF grammar sampler (``AnswerGrammar.to_gbnf``) on the first tries' prompts.
6. The refiner's pipeline on llama.cpp for each of: the file as is / converted to Q8_0, the paper's
   prompt order / fixed-first; forbid_repeat; best-of-4 at temperature 0.7; and the random and PGRL
   proposers on the same transitions (the proposer table).

    python scripts/bench_llm.py --transitions 8 --threads 2 --out docs/results/refine

Writes ``bench_llm.json``, ``bench_llm.md`` and ``bench_llm.png`` in ``--out``; ratios are to the
transformers engine measured in the same run.  The machine's load average is recorded at the start
and the end (a shared machine makes every figure slower).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

import magrid  # noqa: F401  (quiet grid2op import first)
from magrid.errors import run_script


class Recorder:
    """A backend that keeps every request and completion (and the engine's own timings)."""

    def __init__(self, backend: Any) -> None:
        self.backend = backend
        self.name = backend.name
        self.log: list[tuple[Any, Any, dict[str, float]]] = []

    def identity(self) -> dict[str, Any]:
        return self.backend.identity()

    def complete(self, request: Any) -> Any:
        completion = self.backend.complete(request)
        self.log.append((request, completion, dict(getattr(self.backend, "last", {}))))
        return completion


def pipeline(
    collected: Any, backend: Any, order: str = "paper", shadows: tuple[str, ...] = (), **proposer: Any
) -> dict[str, Any]:
    """The refiner's K = 3 tries on every collected transition (and each shadow's); records, wall time."""
    from magrid.config import RefineConfig
    from magrid.llm.audit import proposer_rows
    from magrid.llm.prompt import PromptBuilder
    from magrid.llm.refiner import LLMProposer, PGRLProposer, RandomProposer, Refiner

    env = collected.env
    builder = PromptBuilder(
        env.action_sets, env.safety, "safety", overload_threshold=env.danger_rho, order=order
    )
    others = {"random": RandomProposer(builder, 4, seed=0), "pgrl": PGRLProposer(env.action_sets)}
    chosen = LLMProposer(backend, builder, 4, seed=0, **proposer)
    with tempfile.TemporaryDirectory() as tmp:
        refiner = Refiner(
            RefineConfig(tries=3), chosen, collected.layout, 0.99, tmp, shadows=[others[k] for k in shadows]
        )
        t0 = time.perf_counter()
        for snap in collected.snapshots:
            refiner.refine(snap, collected.buffer, 1)
        wall = time.perf_counter() - t0
        records = [json.loads(x) for x in (Path(tmp) / "refinements.jsonl").read_text().splitlines()]
    for r in records:
        r.pop("rho_state", None), r.pop("rho_after", None), r.pop("rho_original_after", None)
    rows = proposer_rows(records)
    return {"wall_s": wall, "records": records, "row": rows[0], "rows": rows}


def answers_summary(log: list[tuple[Any, Any, dict[str, float]]], n_line: int) -> dict[str, Any]:
    from magrid.llm.parse import parse_answer

    latencies = [c.latency_s for _, c, _ in log]
    parsed = [
        parse_answer(c.text, n_line, allowed_lines=r.allowed_lines).parsed for r, c, _ in log if not c.error
    ]
    first = [c.latency_s for r, c, _ in log if "Also rejected" not in r.prompt]
    retry = [c.latency_s for r, c, _ in log if "Also rejected" in r.prompt]
    return {
        "answers": len(log),
        "errors": sum(bool(c.error) for _, c, _ in log),
        "parse_rate": sum(parsed) / max(len(log), 1),
        "s_per_answer": statistics.mean(latencies) if latencies else None,
        "s_first_try": statistics.mean(first) if first else None,
        "s_retry": statistics.mean(retry) if retry else None,
        "prompt_tokens": statistics.mean(c.prompt_tokens for _, c, _ in log) if log else None,
        "new_tokens": statistics.mean(c.new_tokens for _, c, _ in log) if log else None,
        "evaluated_tokens": statistics.mean(m.get("evaluated", 0) for _, _, m in log) if log else None,
    }


def transformers_speeds(backend: Any, prompts: list[str], threads: int) -> dict[str, float]:
    """Prompt tokens/s (one forward pass over a fresh prompt) and generated tokens/s (32 greedy
    tokens after it, the prompt's time taken off)."""
    import torch

    from magrid.llm.backends import SYSTEM

    torch.set_num_threads(threads)
    tok, model = backend._tokenizer, backend._model
    pp, gen = [], []
    for prompt in prompts:
        messages = [{"role": "system", "content": SYSTEM}, {"role": "user", "content": prompt}]
        ids = tok.apply_chat_template(
            messages, add_generation_prompt=True, return_tensors="pt", return_dict=True
        )["input_ids"]
        with torch.no_grad():
            t0 = time.perf_counter()
            model(ids)
            forward = time.perf_counter() - t0
            t0 = time.perf_counter()
            model.generate(
                ids, max_new_tokens=33, min_new_tokens=33, do_sample=False, pad_token_id=tok.eos_token_id
            )
            total = time.perf_counter() - t0
        pp.append(ids.shape[1] / forward)
        gen.append(32 / max(total - forward, 1e-6))
    return {"prompt_tok_s": statistics.median(pp), "gen_tok_s": statistics.median(gen)}


def llamacpp_speeds(backend: Any, prompts: list[str]) -> dict[str, float]:
    pp, gen = [], []
    for prompt in prompts:
        ids = backend.tokenize(backend.chat_text(prompt), special=True)
        backend._tokens = []  # nothing reused: a fresh prompt
        t0 = time.perf_counter()
        logits = backend._feed(ids)
        pp.append(len(ids) / (time.perf_counter() - t0))
        tokens = list(ids)
        t0 = time.perf_counter()
        for _ in range(32):
            tokens.append(int(logits.argmax()))
            logits = backend._feed(tokens)
        gen.append(32 / (time.perf_counter() - t0))
    return {"prompt_tok_s": statistics.median(pp), "gen_tok_s": statistics.median(gen)}


def gbnf_answers(backend: Any, requests: list[Any], n_line: int) -> dict[str, Any]:
    """llama.cpp's grammar sampler with :meth:`AnswerGrammar.to_gbnf`, greedy, on ``requests``."""
    from llama_cpp import LlamaGrammar

    from magrid.llm.parse import AnswerGrammar, parse_answer

    llm = backend._llm
    times, parsed, texts = [], [], []
    for request in requests:
        grammar = LlamaGrammar.from_string(
            AnswerGrammar(request.allowed_lines, request.max_changes).to_gbnf(), verbose=False
        )
        ids = backend.tokenize(backend.chat_text(request.prompt), special=True)
        t0 = time.perf_counter()
        out = llm.create_completion(
            ids, max_tokens=64, temperature=0.0, repeat_penalty=1.0, grammar=grammar, seed=request.seed
        )
        times.append(time.perf_counter() - t0)
        text = out["choices"][0]["text"]
        texts.append(text)
        parsed.append(parse_answer(text, n_line, allowed_lines=request.allowed_lines).parsed)
    backend._tokens = list(llm.input_ids[: llm.n_tokens])  # what llama.cpp's state holds now
    return {"s_per_answer": statistics.mean(times), "parse_rate": sum(parsed) / len(parsed), "texts": texts}


def load_average() -> list[float]:
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except OSError:
        return []


def main() -> None:
    from magrid.llm.backends import EmbeddedBackend, LlamaCppBackend
    from magrid.llm.snapshots import collect

    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--transitions", type=int, default=8)
    parser.add_argument("--threads", type=int, default=2, help="CPU threads of both engines")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default="docs/results/refine")
    parser.add_argument("--skip-variants", action="store_true", help="only the engine comparison")
    parser.add_argument("--quick", action="store_true", help="of the variants, only the default one")
    parser.add_argument("--render", metavar="JSON", help="only write the .md and .png of a bench_llm.json")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.render:
        result = json.loads(Path(args.render).read_text())
        (out / "bench_llm.md").write_text(markdown(result))
        plot(result, out / "bench_llm.png")
        return
    result: dict[str, Any] = {"threads": args.threads, "load_average_start": load_average()}
    t_start = time.perf_counter()

    collected = collect("ieee36", n=args.transitions, seed=args.seed, max_decisions=1000)
    n_line = collected.env.action_sets.n_line
    result["transitions"] = len(collected.snapshots)
    print(f"{len(collected.snapshots)} transitions collected")

    # -- transformers: the baseline, through the real pipeline ---------------------------------------
    hf = EmbeddedBackend(threads=args.threads)
    dequantised = (hf.dequantised_folder() / "config.json").exists()
    t0 = time.perf_counter()
    hf.load()
    result["transformers_load_s"] = time.perf_counter() - t0
    result["transformers_load_dequantised_first"] = not dequantised
    hf_rec = Recorder(hf)
    hf_run = pipeline(collected, hf_rec)
    requests = [r for r, _, _ in hf_rec.log]
    result["transformers"] = answers_summary(hf_rec.log, n_line)
    result["transformers"]["pipeline"] = hf_run["row"]
    print("transformers:", result["transformers"])

    # -- llama.cpp on the same requests, same order ------------------------------------------------
    t0 = time.perf_counter()
    lc = LlamaCppBackend(threads=args.threads)
    lc.load()
    result["llamacpp_load_s"] = time.perf_counter() - t0
    lc_rec = Recorder(lc)
    for request in requests:
        lc_rec.complete(request)
    result["llamacpp"] = answers_summary(lc_rec.log, n_line)
    same = [a.text == b.text for (_, a, _), (_, b, _) in zip(hf_rec.log, lc_rec.log, strict=True)]
    result["llamacpp"]["same_answer_as_transformers"] = sum(same) / len(same)
    # the same requests in reverse order on a fresh model; three of them with another thread count
    fresh = LlamaCppBackend(threads=args.threads)
    again = {i: fresh.complete(requests[i]).text for i in reversed(range(len(requests)))}
    repeat = [again[i] == c.text for i, (_, c, _) in enumerate(lc_rec.log)]
    result["llamacpp"]["repeat_rate_reversed_fresh"] = sum(repeat) / len(repeat)
    other = LlamaCppBackend(threads=1 if args.threads != 1 else 2)
    threads_same = [other.complete(r).text == c.text for r, c, _ in lc_rec.log[:3]]
    result["llamacpp"]["repeat_rate_other_threads"] = sum(threads_same) / len(threads_same)
    print("llama.cpp:", result["llamacpp"])

    # -- raw speeds ----------------------------------------------------------------------------------
    first_prompts = [r.prompt for r in requests if "Also rejected" not in r.prompt][:3]
    result["transformers"].update(transformers_speeds(hf, first_prompts, args.threads))
    result["llamacpp"].update(llamacpp_speeds(lc, first_prompts))
    print("speeds:", {k: result[k]["prompt_tok_s"] for k in ("transformers", "llamacpp")})

    # -- llama.cpp's GBNF sampler ------------------------------------------------------------------
    firsts = [r for r in requests if "Also rejected" not in r.prompt]
    gbnf = gbnf_answers(lc, firsts, n_line)
    result["llamacpp_gbnf"] = {k: v for k, v in gbnf.items() if k != "texts"}
    mask_first = [c.text for r, c, _ in lc_rec.log if "Also rejected" not in r.prompt]
    result["llamacpp_gbnf"]["same_answer_as_mask"] = sum(
        a == b for a, b in zip(gbnf["texts"], mask_first, strict=True)
    ) / len(firsts)
    print("gbnf:", result["llamacpp_gbnf"])
    # transformers with one thread (a training run's torch threads), the same requests
    if not args.skip_variants and args.threads != 1:
        one = EmbeddedBackend(threads=1)
        one._model, one._tokenizer = hf._model, hf._tokenizer
        one_rec = Recorder(one)
        for request in requests:
            one_rec.complete(request)
        result["transformers_1_thread"] = answers_summary(one_rec.log, n_line)
        print("transformers, 1 thread:", result["transformers_1_thread"])
    hf_log = hf_rec.log
    del hf, hf_rec

    # -- the pipeline on llama.cpp: variants -------------------------------------------------------
    variants: dict[str, Any] = {}
    if not args.skip_variants:
        default = {"weights": "q8_0"}
        specs = [
            ("as-is, paper order", {"weights": "as-is"}, "paper", {}),
            ("as-is, fixed-first", {"weights": "as-is"}, "fixed-first", {}),
            ("q8_0, paper order", default, "paper", {}),
            (
                "q8_0, fixed-first (+ random, pgrl shadows)",
                default,
                "fixed-first",
                {"shadows": ("random", "pgrl")},
            ),
            ("q8_0, fixed-first, forbid_repeat", default, "fixed-first", {"forbid_repeat": True}),
            (
                "q8_0, fixed-first, best of 4 (T 0.7)",
                {**default, "temperature": 0.7},
                "fixed-first",
                {"samples": 4},
            ),
            ("q8_0, fixed-first, 1 sample (T 0.7)", {**default, "temperature": 0.7}, "fixed-first", {}),
        ]
        if args.quick:
            specs = [spec for spec in specs if spec[0].startswith("q8_0, fixed-first (+")]
        elif args.threads != 1:
            specs += [
                ("as-is, paper order, 1 thread", {"weights": "as-is", "threads": 1}, "paper", {}),
                ("q8_0, fixed-first, 1 thread", {"weights": "q8_0", "threads": 1}, "fixed-first", {}),
            ]
        for label, engine, order, extra in specs:
            backend = LlamaCppBackend(**{"threads": args.threads, **engine})
            t0 = time.perf_counter()
            backend.load()
            load = time.perf_counter() - t0
            rec = Recorder(backend)
            run = pipeline(collected, rec, order=order, **extra)
            variants[label] = {
                "load_s": load,
                **answers_summary(rec.log, n_line),
                "pipeline": run["row"],
                "proposers": run["rows"],
            }
            print(label, {k: variants[label][k] for k in ("s_per_answer", "s_first_try", "s_retry")})
            if label.startswith("q8_0, paper order"):  # the transformers requests again, for agreement
                again = [backend.complete(r).text for r in requests]
                same = [a == c.text for a, (_, c, _) in zip(again, hf_log, strict=True)]
                variants[label]["same_answer_as_transformers"] = sum(same) / len(same)
    result["variants"] = variants
    result["load_average_end"] = load_average()
    result["wall_s"] = time.perf_counter() - t_start

    (out / "bench_llm.json").write_text(json.dumps(result, indent=2, default=float))
    (out / "bench_llm.md").write_text(markdown(result))
    plot(result, out / "bench_llm.png")
    print((out / "bench_llm.md").read_text())


def _f(value: Any, fmt: str = "{:.2f}") -> str:
    return "-" if value is None else fmt.format(value)


def markdown(res: dict[str, Any]) -> str:
    hf, lc, gb = res["transformers"], res["llamacpp"], res["llamacpp_gbnf"]
    base = hf["s_per_answer"]
    lines = [
        f"# Embedded LLM engines, ieee36, {res['transitions']} stored transitions x K = 3 tries, "
        f"{res['threads']} thread(s)",
        "",
        f"Load average {res['load_average_start']} at the start, {res['load_average_end']} at the end "
        f"(2 cores, shared); {res['wall_s'] / 60:.1f} min in all.",
        "",
        *([res["install"], ""] if "install" in res else []),
        "| | transformers (fp32) | llama.cpp (default: the Q4_1 file as Q8_0) | llama.cpp, GBNF sampler |",
        "|---|---|---|---|",
        f"| load | {_f(res['transformers_load_s'])} s | {_f(res['llamacpp_load_s'])} s | |",
        f"| prompt tokens/s (fresh prompt) | {_f(hf['prompt_tok_s'], '{:.0f}')} "
        f"| {_f(lc['prompt_tok_s'], '{:.0f}')} | |",
        f"| generated tokens/s | {_f(hf['gen_tok_s'], '{:.1f}')} | {_f(lc['gen_tok_s'], '{:.1f}')} | |",
        f"| s per constrained answer (the pipeline's sequence) | {_f(base)} | {_f(lc['s_per_answer'])} "
        f"(x{lc['s_per_answer'] / base:.2f} of transformers') | |",
        f"| - first tries (new prompt) | {_f(hf['s_first_try'])} | {_f(lc['s_first_try'])} "
        f"| {_f(gb['s_per_answer'])} |",
        f"| - retries (prompt shared but the failures) | {_f(hf['s_retry'])} | {_f(lc['s_retry'])} | |",
        f"| prompt tokens (llama.cpp: evaluated, not reused) | {_f(hf['prompt_tokens'], '{:.0f}')} "
        f"| {_f(lc['prompt_tokens'], '{:.0f}')} ({_f(lc['evaluated_tokens'], '{:.0f}')}) | |",
        f"| parse rate | {100 * hf['parse_rate']:.0f} % | {100 * lc['parse_rate']:.0f} % "
        f"| {100 * gb['parse_rate']:.0f} % |",
        f"| same answer as transformers | | {100 * lc['same_answer_as_transformers']:.0f} % "
        f"| {100 * gb['same_answer_as_mask']:.0f} % of the mask's |",
        f"| same answer again (reverse order, fresh model; 3 with other threads) | "
        f"| {100 * lc['repeat_rate_reversed_fresh']:.0f} %; "
        f"{100 * lc['repeat_rate_other_threads']:.0f} % | |",
        "",
    ]
    if "transformers_1_thread" in res:
        one = res["transformers_1_thread"]
        lines += [
            f"transformers with 1 thread (a training run's torch threads) on the same requests: "
            f"{_f(one['s_per_answer'])} s per answer ({_f(one['s_first_try'])} first tries, "
            f"{_f(one['s_retry'])} retries).",
            "",
        ]
    if res["variants"]:
        lines += [
            "## The refiner's pipeline on llama.cpp (its own prompts)",
            "",
            "Best of 4: seconds per answer, a try asking 4; evaluated tokens: per answer, not reused.",
            "",
            "| variant | s per answer | first try | retry | evaluated tokens | tries | accepted "
            "| same action | reward change (accepted) |",
            "|---|---|---|---|---|---|---|---|---|",
        ]
        for label, v in res["variants"].items():
            row = v["pipeline"]
            lines.append(
                f"| {label} | {_f(v.get('s_per_answer'))} | {_f(v.get('s_first_try'))} "
                f"| {_f(v.get('s_retry'))} "
                f"| {_f(v.get('evaluated_tokens'), '{:.0f}')} | {row['tries']} | {row['accepted']} "
                f"| {100 * row['same_action_rate']:.0f} % | {_f(row['reward_change'], '{:+.3f}')} |"
            )
        lines.append("")
        from magrid.llm.audit import rows_markdown

        for label, v in res["variants"].items():
            if len(v.get("proposers", [])) > 1:
                lines += [
                    f"## Proposers on the same transitions ({label})",
                    "",
                    *rows_markdown(v["proposers"]),
                    "",
                ]
            if "same_answer_as_transformers" in v:
                lines += [
                    f"{label}: the same answer as transformers for "
                    f"{100 * v['same_answer_as_transformers']:.0f} % of its requests.",
                    "",
                ]
    return "\n".join(lines)


def plot(res: dict[str, Any], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = [k for k, v in res["variants"].items() if v.get("s_per_answer")]
    labels = ["transformers (paper order)", "llama.cpp, same requests", *(f"llama.cpp {k}" for k in names)]
    values = [res["transformers"]["s_per_answer"], res["llamacpp"]["s_per_answer"]] + [
        res["variants"][k]["s_per_answer"] for k in names
    ]
    fig, ax = plt.subplots(figsize=(9, 0.45 * len(labels) + 1.2))
    ax.barh(labels[::-1], values[::-1], color=["#4c72b0"] * (len(labels) - 2) + ["#dd8452", "#999999"])
    ax.axvline(1.0, color="k", lw=0.8, ls="--")
    ax.set_xlabel(f"s per constrained answer (ieee36, K = 3 tries, {res['threads']} thread(s))")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    run_script(main)
