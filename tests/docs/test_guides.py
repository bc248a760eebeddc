"""Every runnable code block of every guide runs, in order, in an empty folder, and exits 0.

The blocks are what a user copies; running them keeps the guides true to the CLI and the API.
The extraction itself is checked on a small guide written here.
"""

import pytest
from guide_blocks import GUIDES, blocks, guide_env, run_block

GUIDE_FILES = sorted(GUIDES.glob("*.md"))


def test_guides_exist_and_have_runnable_blocks():
    names = {p.stem for p in GUIDE_FILES}
    assert {"quickstart", "robot", "nav2-map", "reproduce", "neuromorphic"} <= names
    for path in GUIDE_FILES:
        assert blocks(path), f"{path.name} has no runnable block"


def test_extraction_follows_the_convention(tmp_path):
    md = tmp_path / "g.md"
    md.write_text(
        "# G\n\n```bash\necho one\n```\n\n```console\nrm -rf /\n```\n\n<!-- needs: shared -->\n"
        "```python\nprint(2)\n```\n\n- item\n\n    ```bash\n    echo indented\n    ```\n"
    )
    found = blocks(md)
    assert [(b.lang, b.code, b.needs) for b in found] == [
        ("bash", "echo one\n", ()),
        ("python", "print(2)\n", ("shared",)),
        ("bash", "echo indented\n", ()),
    ]
    assert found[0].line == 3


def test_a_failing_block_is_seen(tmp_path):
    md = tmp_path / "g.md"
    md.write_text("```bash\nspikenav plan --model missing.npz --start 0,0 --goal 1,1\n```\n")
    (block,) = blocks(md)
    done = run_block(block, tmp_path, guide_env(tmp_path / "bin"))
    assert done.returncode == 2 and done.stderr.strip().count("\n") == 0, done.stderr


@pytest.mark.slow  # each guide trains, imports or exports for real: tens of seconds
@pytest.mark.parametrize("guide", GUIDE_FILES, ids=lambda p: p.stem)
def test_guide_blocks_run(guide, tmp_path):
    env, work = guide_env(tmp_path / "bin"), tmp_path / "work"
    work.mkdir()
    skipped, ran = [], 0
    for block in blocks(guide):
        why = block.missing()
        if why:
            skipped.append(f"line {block.line}: {why}")
            continue
        done = run_block(block, work, env)
        assert done.returncode == 0, (
            f"{guide.name}:{block.line} ({block.lang}) exited {done.returncode}\n"
            f"--- code\n{block.code}"
            f"--- stdout\n{done.stdout[-3000:]}\n--- stderr\n{done.stderr[-3000:]}"
        )
        ran += 1
    if skipped:
        pytest.skip(f"{guide.name}: {ran} block(s) ran and passed; skipped {'; '.join(skipped)}")
