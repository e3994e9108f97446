"""``pomsat bench``'s progress: tqdm frames only on a terminal, whole lines in a pipe or a file."""

from __future__ import annotations

import fcntl
import os
import pty
import struct
import subprocess
import sys
import termios
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def suite_file(folder: Path) -> Path:
    path = folder / "prog.yaml"
    path.write_text(
        "name: prog\nlimits: {time_s: 20, mem_mb: 512}\nrepetitions: 3\n"
        f"instances:\n  - {REPO}/examples/paper-m1.yaml\n  - {REPO}/examples/paper-m3.yaml\n"
        "configurations:\n  - {name: kl, solver: kissat, encoding: layered}\n")
    return path


def test_piped_stderr_gets_plain_lines(tmp_path: Path) -> None:
    done = subprocess.run([sys.executable, "-m", "pomsat", "bench", str(suite_file(tmp_path)),
                           "--jobs", "1", "--results", str(tmp_path / "res")],
                          capture_output=True, text=True, cwd=REPO, timeout=300)
    assert done.returncode == 0, done.stderr
    assert "\r" not in done.stderr and "\x1b" not in done.stderr, repr(done.stderr)
    lines = [line for line in done.stderr.splitlines() if line.startswith("pomsat: prog: ")]
    assert lines, done.stderr
    last = lines[-1]
    assert last.startswith("pomsat: prog: 6/6 tasks (100%), "), last
    counts = last.split("(100%), ", 1)[1].split(", ")  # e.g. "SAT 6": the statuses of all six
    assert sum(int(part.rsplit(" ", 1)[1]) for part in counts) == 6, last
    assert [int(line.split(": ")[2].split("/")[0]) for line in lines] == list(range(1, 7))


def test_a_terminal_gets_the_bar(tmp_path: Path) -> None:
    """stderr on a pseudo-terminal: tqdm draws (carriage-return frames), no plain lines."""
    leader, follower = pty.openpty()
    # a terminal of 100 x 30 (a fresh pseudo-terminal says 0 x 0, and tqdm draws nothing then)
    fcntl.ioctl(follower, termios.TIOCSWINSZ, struct.pack("HHHH", 30, 100, 0, 0))
    try:
        proc = subprocess.Popen([sys.executable, "-m", "pomsat", "bench", str(suite_file(tmp_path)),
                                 "--jobs", "1", "--results", str(tmp_path / "res")],
                                stdout=subprocess.PIPE, stderr=follower, cwd=REPO)
        os.close(follower)
        chunks = []
        while True:
            try:
                data = os.read(leader, 4096)
            except OSError:  # the child closed the terminal
                break
            if not data:
                break
            chunks.append(data)
        proc.communicate(timeout=300)
    finally:
        os.close(leader)
    text = b"".join(chunks).decode(errors="replace")
    assert proc.returncode == 0, text
    assert "\r" in text and "6/6" in text, repr(text)
    assert "pomsat: prog: " not in text
