"""Make tests/ importable (oracle, satcheck, fakes helpers) for a plain `pytest`; pomsat itself is
installed. And the two tiers: ``python -m pytest -q`` runs everything (``.ci/run``);
``python -m pytest -m "not slow" -q`` is the fast tier (docs/architecture.md "Tests").

A test is slow when it is marked ``@pytest.mark.slow``, when its module is in :data:`SLOW_MODULES`
(end to end: many ``python -m pomsat`` processes, solvers on the paper's instances, long property
searches) or when it is in :data:`SLOW_TESTS` (a slow test in an otherwise quick module). The
lists were made from per-test durations measured on the 2-core machine; a new module
is in the fast tier until it is added here.
"""

import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))

#: modules whose every test belongs to the slow tier
SLOW_MODULES = frozenset({
    "test_chain_export",  # every test there runs Storm on an exported chain
    "test_answers_cli", "test_api", "test_array_local", "test_auto", "test_auto_budget",
    "test_bad_input", "test_bench", "test_bombs", "test_boundary_23b", "test_calibrate",
    "test_certified_family", "test_certify", "test_containment", "test_draw", "test_encodings",
    "test_executor", "test_exit_codes", "test_explicit", "test_generate_cnf",
    "test_gridworlds", "test_incremental", "test_instances", "test_instances_provenance",
    "test_instances_tex", "test_load_deadline", "test_objectives", "test_paper_smallest",
    "test_prepass", "test_prism", "test_pysat_solver", "test_race", "test_racing_tasks",
    "test_report", "test_result_files", "test_slurm", "test_small_default", "test_solve_cli",
    "test_supervisor_attacks", "test_task_claims", "test_traps", "test_usage_errors",
    "test_verify", "test_wheel_install",
})
#: single tests (node ids, or their prefix before the parameters) of the slow tier in quick modules
SLOW_TESTS = (
    "tests/test_conventions.py::test_models_read_the_same_in_both_conventions",
    "tests/test_conventions.py::test_literal_array_reads_exactly_what_the_strict_reader_reads",
    "tests/test_families.py::test_hallway_wall_follower_wins_within_the_papers_k[HW9]",
    "tests/test_families.py::test_the_largest_presets_generate_in_a_few_seconds",
    "tests/test_families.py::test_hallway_wall_follower_wins_within_the_papers_k[HW7]",
    "tests/test_families.py::test_hallway_wall_follower_wins_within_the_papers_k[HW8]",
    "tests/test_cli_help.py::test_compile_memory_auto_writes_one_cnf_per_size",
    "tests/test_array_packing.py::test_collect_summarises_ten_thousand_tasks_in_a_few_lines",
    "tests/test_array_packing.py::test_packed_element_tasks_are_classified_per_task",
    "tests/test_array_packing.py::test_packed_run_folder_and_resubmission",
    "tests/test_cassandra_writer.py::test_generate_pomdp_round_trips[hallway:HW1-False]",
    "tests/test_cnfcheck.py::test_large_file_is_fast",
    "tests/test_doctests.py::test_docstring_examples[pomsat.api]",
    "tests/test_doctests.py::test_docstring_examples[pomsat.runners.report.plots]",
    "tests/test_exact_io.py::test_every_format_reads_back_the_same_model_and_answer",
    "tests/test_families.py::test_comb_has_the_papers_state_count[HW9]",
    "tests/test_families.py::test_comb_layouts_are_seeded_and_differ_between_seeds",
    "tests/test_families.py::test_escape_has_exactly_n4_plus_3_states[Escape11]",
    "tests/test_families.py::test_escape_has_exactly_n4_plus_3_states[Escape12]",
    "tests/test_families.py::test_hallway_blind_strategies_lose_complete[HW2]",
    "tests/test_families.py::test_hallway_blind_strategies_lose_complete[HW3]",
    "tests/test_families.py::test_hallway_has_the_papers_state_count[HW6]",
    "tests/test_families.py::test_hallway_has_the_papers_state_count[HW7]",
    "tests/test_families.py::test_hallway_has_the_papers_state_count[HW8]",
    "tests/test_families.py::test_hallway_has_the_papers_state_count[HW9]",
    "tests/test_families.py::test_hallway_paper_controller_wins_with_two_memory_states_at_the_papers_k",
    "tests/test_families.py::test_native_round_trip_is_identical[.yaml-hallway-HW1]",
    "tests/test_families.py::test_rocksample_has_the_paper_count_plus_goal_and_destroyed[RS9]",
    "tests/test_families.py::test_small_comb_needs_memory",
    "tests/test_layers.py::test_compiler_importing_runners_is_reported",
    "tests/test_layers.py::test_no_module_imports_against_the_layer_order",
    "tests/test_layers.py::test_only_the_named_modules_start_processes",
    "tests/test_layers.py::test_the_check_sees_an_upward_edge[from pomsat.compiler.model import Pomdp-False]",
    "tests/test_layers.py::test_the_check_sees_an_upward_edge[from pomsat.runners.cli.options import ENCODINGS-True]",
    "tests/test_layers.py::test_the_check_sees_an_upward_edge[from pomsat.runners.process.executor import Limits-False]",
    "tests/test_new_solver_suite.py::test_copied_solver_runs_a_suite",
    "tests/test_readers.py::test_drn_50k_states",
    "tests/test_readers.py::test_fast_path_reads_what_the_line_path_reads",
    "tests/test_readers.py::test_hallways[hallway-20-goals0]",
    "tests/test_readers.py::test_hallways[hallway2-16-goals1]",
    "tests/test_slurm_render.py::test_any_other_value_stays_one_quoted_directive",
    "tests/test_structure.py::test_answers_are_spelt_only_in_the_result_module",
    "tests/test_transitions.py::test_a_drn_model_is_read_into_arrays_and_repeated_successors_still_add_up",
    "tests/test_transitions.py::test_loading_a_big_json_model_makes_no_python_object_per_transition",
)
#: tests of slow modules kept in the fast tier: one end-to-end solve through the command line
#: and the API's README example, so that the fast tier still runs pomsat as a user does
FAST_TESTS = (
    "tests/test_solve_cli.py::test_m3_winning_strategy_plays_a_at_s0[kissat]",
    "tests/test_api.py::test_readme_python_api_runs_as_written",
)


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    for item in items:
        module = item.nodeid.split("::", 1)[0].rsplit("/", 1)[-1].removesuffix(".py")
        if item.nodeid.startswith(FAST_TESTS):
            continue
        if module in SLOW_MODULES or item.nodeid.startswith(SLOW_TESTS):
            item.add_marker(pytest.mark.slow)
