"""The shader tree keeps its shape: functions that fit on a screen, a skin.frag that only composes."""

from __future__ import annotations

import re
from importlib import resources

MAX_FUNCTION_LINES = 80
MAX_SKIN_FRAG_CONDITIONALS = 15
_FUNCTION = re.compile(r"^\s*[A-Za-z_]\w*\s+([A-Za-z_]\w*)\s*\(")
_CONDITIONAL = re.compile(r"^\s*#\s*(if|ifdef|ifndef|elif|else|endif)\b")


def _shader_files():
    folder = resources.files("dermis") / "shaders"
    return sorted((f.name, f.read_text()) for f in folder.iterdir() if f.name.endswith((".glsl", ".frag", ".vert", ".geom")))


def function_lengths(text: str) -> dict[str, int]:
    """Lines of each top-level function body in GLSL source, from its signature to its closing brace."""
    lengths, depth, start, name = {}, 0, None, None
    for i, line in enumerate(text.split("\n")):
        code = line.split("//")[0]
        if depth == 0 and not code.strip().startswith("#"):
            match = _FUNCTION.match(code)
            if match:
                start, name = i, match.group(1)
        depth += code.count("{") - code.count("}")
        if depth == 0 and start is not None and "}" in code:
            lengths[name] = i - start + 1
            start = None
    return lengths


def test_the_measure_sees_a_long_function():
    body = "\n".join(f"    x += {i}.0;" for i in range(90))
    assert function_lengths("float f(float x) {\n" + body + "\n    return x;\n}\n") == {"f": 93}
    assert function_lengths("struct S {\n    float a;\n};\nvoid g() { }\n") == {"g": 1}


def test_no_shader_function_is_longer_than_a_screen():
    long = [f"{file}:{name} ({n} lines)" for file, text in _shader_files()
            for name, n in function_lengths(text).items() if n > MAX_FUNCTION_LINES]
    assert not long, f"GLSL functions over {MAX_FUNCTION_LINES} lines: {', '.join(long)}"


def test_skin_frag_only_composes():
    text = dict(_shader_files())["skin.frag"]
    conditionals = [line for line in text.split("\n") if _CONDITIONAL.match(line)]
    assert len(conditionals) <= MAX_SKIN_FRAG_CONDITIONALS, conditionals
    assert "void main()" in text
    # every model shades through the one dispatch, not from main
    assert "shade_skin(" in text and "paper_" not in text and "physical_" not in text
