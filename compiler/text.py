"""User strings on one line: the escaping every file pomsat writes applies to names it did not make.

Model, state, action, observation and label names, file names and command lines come from the
user. Written raw into a line-oriented file they can end the line and start another: a model
named ``"m3\\np cnf 1 2\\n1 0\\n-1 0\\nc"`` would put a second header and two clauses into the
CNF's comments. Every writer of a line-oriented format therefore passes user strings through one
of these functions:

* :func:`one_line`: control characters (and the Unicode line/paragraph separators) become
  JSON-style escapes (``\\n``, ``\\t``, ``\\u001b``), so the text stays on one line; ``ascii=True``
  escapes non-ASCII too (DIMACS). It is a guard for free text (messages, comments), not a codec:
  backslashes are kept as they are, so a name already quoted by :func:`token` passes unchanged.
* :func:`token`: a name as one whitespace-free word: unchanged when it is a plain word, else a
  JSON string (``"a b"``, ``"m3\\np cnf"``) — the quoting Storm's DRN labels use as well.
"""

from __future__ import annotations

import json
import re
import unicodedata

_PLAIN = re.compile(r"[A-Za-z0-9_.:/+=@,-]+")
_SHORT = {"\n": "\\n", "\r": "\\r", "\t": "\\t", "\b": "\\b", "\f": "\\f"}


def _unsafe(ch: str, ascii_only: bool) -> bool:
    if ascii_only and ord(ch) > 126:
        return True
    return unicodedata.category(ch) in ("Cc", "Cf", "Zl", "Zp", "Cs", "Co", "Cn") and ch != " "


def one_line(text: object, *, ascii: bool = False) -> str:
    """``text`` with every character that could end or hide a line escaped, JSON style.

    >>> one_line("m3\\np cnf 1 2")
    'm3\\\\np cnf 1 2'
    >>> one_line("caf\\u00e9"), one_line("caf\\u00e9", ascii=True)
    ('café', 'caf\\\\u00e9')
    >>> one_line(token("a\\nb")) == token("a\\nb")
    True
    """
    s = str(text)
    if not any(_unsafe(ch, ascii) for ch in s):
        return s
    out = []
    for ch in s:
        if not _unsafe(ch, ascii):
            out.append(ch)
        elif ch in _SHORT:
            out.append(_SHORT[ch])
        elif ord(ch) <= 0xFFFF:
            out.append(f"\\u{ord(ch):04x}")
        else:  # a surrogate pair, as JSON writes it
            v = ord(ch) - 0x10000
            out.append(f"\\u{0xD800 + (v >> 10):04x}\\u{0xDC00 + (v & 0x3FF):04x}")
    return "".join(out)


def token(text: object) -> str:
    """``text`` as one word: itself if plain (letters, digits, ``_.:/+=@,-``), else a JSON string.

    >>> token("m3"), token("a b"), token("m3\\np cnf")
    ('m3', '"a b"', '"m3\\\\np cnf"')
    >>> token("")
    '""'
    """
    s = str(text)
    if _PLAIN.fullmatch(s):
        return s
    return json.dumps(s, ensure_ascii=True)


_TEX_SPECIAL = {"\\": r"\textbackslash{}", "&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#", "_": r"\_",
                "{": r"\{", "}": r"\}", "~": r"\textasciitilde{}", "^": r"\textasciicircum{}"}


def tex_escape(text: object) -> str:
    """LaTeX-safe text on one line (a newline in a name must not end a ``%`` comment)."""
    return "".join(_TEX_SPECIAL.get(ch, ch) for ch in one_line(text))


def md_escape(text: object) -> str:
    """Markdown-table-safe text on one line: no cell separator, no raw HTML."""
    return one_line(text).replace("|", "\\|").replace("<", "&lt;")


#: the longest stem pomsat gives a work file made from a user's name (file systems allow 255 bytes,
#: and the stem gets suffixes such as ``-fsc-obs-mu2-layered-k123.incremental.jsonl``)
STEM_MAX = 100


def file_stem(name: str, limit: int = STEM_MAX) -> str:
    """``name`` as a file name's stem: characters other than letters, digits, ``-_.`` become ``_``,
    and a stem longer than ``limit`` keeps its start and gets a hash of the whole name (so two
    long names stay apart). Records keep the full name; only work files are named by this.

    >>> file_stem("escape:3 mu=2")
    'escape_3_mu_2'
    >>> stem = file_stem("m" * 230); len(stem), stem[:3], stem == file_stem("m" * 229 + "n")
    (100, 'mmm', False)
    """
    safe = "".join(c if c.isascii() and (c.isalnum() or c in "-_.") else "_" for c in name)
    if len(safe) <= limit:
        return safe
    import hashlib  # noqa: PLC0415 - only for a long name

    digest = hashlib.sha256(name.encode("utf-8", "surrogatepass")).hexdigest()[:12]
    return f"{safe[:limit - len(digest) - 1]}-{digest}"
