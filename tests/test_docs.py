"""The README and the tutorial are run: every command and Python example they show, compared with
what it prints now (tests/rundocs.py). A stale number in either fails here."""

from __future__ import annotations

from pathlib import Path

import pytest
import rundocs

pytest_plugins = ("pytester",)


@pytest.mark.parametrize("doc", rundocs.DOCUMENTS)
def test_document_prints_what_it_shows(doc, tmp_path):
    res = rundocs.run_document(rundocs.ROOT / doc, workdir=tmp_path)
    assert res.commands + res.examples >= 5
    assert not res.problems, "\n\n".join(res.problems) + "\n\n(python tests/rundocs.py --update " + doc + ")"


def _doc(tmp_path, text):
    p = tmp_path / "doc.md"
    p.write_text(text)
    return p


def test_a_stale_number_fails(tmp_path):
    ok = _doc(tmp_path, "```console\n$ echo 'lift 1.2345 mN'\nlift 1.23... mN\n```\n")
    assert not rundocs.run_document(ok, workdir=tmp_path / "a").problems
    stale = _doc(tmp_path, "```console\n$ echo 'lift 1.2345 mN'\nlift 1.24... mN\n```\n")
    assert "printed something else" in rundocs.run_document(stale, workdir=tmp_path / "b").problems[0]


def test_elisions():
    assert rundocs.matches("a\n...\nd\n", "a\nb\nc\nd\n")
    assert rundocs.matches("a\n...\nd\n", "a\nd\n")
    assert not rundocs.matches("a\n...\nd\n", "a\nb\n")
    assert rundocs.matches("took ... s, 9.1... Hz", "took 17.7 s, 9.199 Hz\n")
    assert not rundocs.matches("9.1... Hz", "9.2 Hz\n")


def test_a_failing_command_must_show_its_failure(tmp_path):
    quiet = _doc(tmp_path, "```console\n$ false\n```\n")
    assert "exited 1" in rundocs.run_document(quiet, workdir=tmp_path / "a").problems[0]
    shown = _doc(tmp_path, "```console\n$ echo 'flapmech: error: bad' >&2; exit 2\nflapmech: error: bad\n```\n")
    assert not rundocs.run_document(shown, workdir=tmp_path / "b").problems


def test_edit_and_file_directives(tmp_path):
    doc = _doc(tmp_path, "```console\n$ printf 'name = \"a\"\\n[wing]\\nspan_m = 1\\n' > d.toml\n```\n"
                         "<!-- edit: d.toml -->\n```toml\nname = \"b\"\n[wing]\nspan_m = \"2 mm\"\ntaper_ratio = 0.5\n```\n"
                         "<!-- file: d.toml -->\n```toml\nname = \"b\"\n[wing]\nspan_m = \"2 mm\"\n...\n```\n")
    assert not rundocs.run_document(doc, workdir=tmp_path / "w").problems
    assert (tmp_path / "w" / "d.toml").read_text().split("\n")[:4] == ['name = "b"', "[wing]", 'span_m = "2 mm"',
                                                                       "taper_ratio = 0.5"]


def test_every_block_a_reader_may_copy_is_run(tmp_path):
    doc = _doc(tmp_path, "```sh\nflapmech steady\n```\n<!-- not run: setup -->\n```sh\nmake install\n```\n")
    problems = rundocs.run_document(doc, workdir=tmp_path / "w").problems
    assert len(problems) == 1 and "not run" in problems[0]


def test_python_blocks_share_one_namespace(tmp_path):
    doc = _doc(tmp_path, "```pycon\n>>> x = 2\n```\ntext\n```pycon\n>>> print(x + 1)\n3\n```\n")
    res = rundocs.run_document(doc, workdir=tmp_path / "w")
    assert not res.problems and res.examples == 2


def test_flapmech_commands_run_in_their_folder_with_their_output_and_status(tmp_path):
    doc = _doc(tmp_path, "```console\n$ flapmech --version\nflapmech ...\n$ flapmech design export --out d.toml\n"
                         "$ ls d.toml\nd.toml\n$ flapmech design validate missing.toml\n```\n")
    problems = rundocs.run_document(doc, workdir=tmp_path / "w").problems
    assert len(problems) == 1, problems
    assert "exited 2" in problems[0] and "missing.toml: file not found" in problems[0]


def test_an_environment_variable_a_test_sets_is_gone_for_the_next_test(pytester):
    """The documents' commands inherit the test process's environment (tests/rundocs.py), so a
    variable one test leaves behind (dask.distributed's Nanny sets ``OMP_NUM_THREADS`` and, where unset,
    ``OPENBLAS_NUM_THREADS`` to 1 in the process that starts a LocalCluster) would change what a
    later document prints. tests/conftest.py restores the environment after every test."""
    pytester.makeconftest((Path(__file__).parent / "conftest.py").read_text())
    pytester.makepyfile(test_leak="""
        import os

        def test_sets():
            os.environ["FLAPMECH_LEAK_PROBE"] = "1"  # as a library does, behind monkeypatch's back
            os.environ["PATH"] = "changed"
            del os.environ["HOME"]

        def test_sees():
            assert "FLAPMECH_LEAK_PROBE" not in os.environ
            assert os.environ["PATH"] != "changed" and "HOME" in os.environ
    """)
    pytester.runpytest_inprocess("-p", "no:cacheprovider", "-q").assert_outcomes(passed=2)
