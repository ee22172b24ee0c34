"""Shared fixtures: Taichi on the CPU backend, f64, initialised once per test session.

Small scenes hold their data in ti.ndarrays (large ones in fields that go with the
scene, tests/test_storage.py), so tests need no ti.reset between them: each
scene's memory goes with it and compiled kernels are shared (a reset would recompile).
"""
import numpy as np
import pytest

from taichi_gcm.engine import backend


@pytest.fixture(scope="session", autouse=True)
def taichi_cpu():
    backend.init(arch="cpu", precision="f64", seed=0)
    yield


@pytest.fixture
def rng():
    return np.random.default_rng(1234)


@pytest.fixture(scope="session")
def assembly_cache(tmp_path_factory):
    """A per-session genesis cache: each test assembly is generated once per run."""
    import os
    path = tmp_path_factory.mktemp("assemblies")
    old = os.environ.get("TAICHI_GCM_CACHE")
    os.environ["TAICHI_GCM_CACHE"] = str(path)
    yield path
    if old is None:
        os.environ.pop("TAICHI_GCM_CACHE", None)
    else:
        os.environ["TAICHI_GCM_CACHE"] = old


@pytest.fixture(scope="session")
def tiny(assembly_cache):
    from taichi_gcm.runner.request import load_assembly
    return load_assembly("tiny")


@pytest.fixture(scope="session")
def tiny_disc(assembly_cache):
    from taichi_gcm.runner.request import load_assembly
    return load_assembly("tiny-disc")


# ------------------------------------------------------------------ the fast subset
# ``python -m pytest -m fast`` runs the developer's loop: under 2 minutes on 2 cores, with
# >= 70 % line coverage of taichi_gcm/ and render/ (closed forms, validation, architecture,
# file formats, and a few short runs on the tiny specimens that share their fixtures).
# The tests of the subset are listed here, in one place, per test module: "*" marks every
# test of the module, a set of names marks those test functions (with every parametrisation).
# A listed name that the module no longer defines is an error, so renaming a test cannot
# silently drop it from the subset. To add a test: put its name here and check that
# ``python -m pytest -m fast --durations=20`` still finishes in under 2 minutes.
FAST = {
    "test_adaptive.py": "*",
    "test_analysis.py": "*",
    "test_architecture.py": "*",
    "test_bad_input.py": "*",
    "test_calibrate.py": "*",
    "test_envelope.py": "*",
    "test_failure_render.py": {"test_damage_slices_are_the_cracked_fraction_per_cell",
                               "test_failure_panel_has_four_panels_with_growing_cracks",
                               "test_the_detected_plane_is_drawn_as_a_patch",
                               "test_cracks_coloured_by_step_show_early_below_and_late_above"},
    "test_gauges.py": "*",
    "test_input_validation.py": "*",
    "test_labtest_records.py": "*",
    "test_laws.py": "*",
    "test_layouts.py": "*",
    "test_lean.py": "*",
    "test_membrane_follow.py": "*",
    "test_point_law.py": "*",
    "test_progress.py": "*",
    "test_reader.py": "*",
    "test_readme.py": {"test_the_readme_has_its_snippets", "test_the_engine_snippet_runs",
                       "test_the_batch_snippet_names_real_requests"},
    "test_render.py": "*",
    "test_settings.py": "*",
    "test_specimen.py": "*",
    "test_api.py": {"test_bad_input_raises_input_error_before_any_work", "test_bad_run_directory_raises_input_error",
                    "test_brazilian_result_is_the_tensile_strength", "test_notebook_is_valid_and_its_code_compiles"},
    "test_batch.py": {"test_merge_keeps_each_scene_to_its_own_particles",
                      "test_scenes_that_cannot_share_a_kernel_are_refused", "test_a_batch_needs_one_record_interval"},
    "test_bond_closed_form.py": {"test_axial_stiffness_is_Kn", "test_shear_stiffness_is_Ks", "test_bending_stiffness",
                                 "test_twisting_stiffness", "test_elastic_energy_of_a_stretched_and_of_a_broken_bond"},
    "test_campaign.py": {"test_plan_lists_every_run_in_order", "test_summary_fits_mohr_coulomb_through_the_peaks",
                         "test_a_run_still_hardening_at_the_strain_cap_is_left_out_of_the_fit",
                         "test_strain_caps_default_per_test_and_a_shorter_capped_run_is_redone",
                         "test_secant_friction_angles_show_a_bent_envelope",
                         "test_units_group_the_runs_that_can_share_a_kernel"},
    "test_checkpoint.py": {"test_last_two_checkpoints_are_kept", "test_damaged_newest_checkpoint_is_skipped_for_the_previous_one",
                           "test_a_model_that_does_not_match_the_checkpoint_is_refused",
                           "test_a_checkpoint_written_before_cracks_at_peak_existed_resumes",
                           "test_damaged_foreign_or_old_files_are_refused", "test_a_file_reads_back_exactly",
                           "test_an_assembly_npz_is_not_a_checkpoint", "test_a_checkpoint_of_another_kind_is_refused",
                           "test_every_piece_of_run_state_is_checkpointed_or_derived",
                           "test_fresh_run_clears_an_earlier_runs_checkpoints"},
    "test_contacts.py": {"test_grid_search_matches_brute_force", "test_bonded_pairs_never_get_an_unbonded_contact",
                         "test_shear_history_survives_a_rebuild", "test_index_order_sorts_each_particles_candidates_whatever_the_grid"},
    "test_energy.py": {"test_bond_pulled_to_failure_releases_its_strain_energy", "test_energy_needs_its_accumulators",
                       "test_host_panel_change_while_the_particle_presses_on_it_adds_no_imbalance"},
    # (the module's own geneses, timed, are not cached: 2 x ~8 s; the subset's runs use the session's)
    "test_genesis.py": {"test_make_bonds_drops_slivers_and_rescues_lonely_particles",
                        "test_stats_of_the_yade_peer_specimen"},
    "test_invariants.py": {"test_automatic_time_step_keeps_stiff_bonds_stable",
                           "test_time_step_above_critical_is_caught", "test_bond_frame_update_is_the_exact_rotation"},
    "test_labtests.py": {"test_uniaxial_run_directory", "test_scene_rejects_the_wrong_specimen_shape"},
    "test_packaging.py": {"test_every_code_folder_is_a_listed_package", "test_version_from_the_command_and_python_m"},
    "test_properties.py": {"test_cracked_point_without_compression_drops_even_an_underflowing_shear_force",
                           "test_return_mapping_stays_inside_the_envelope",
                           "test_run_settings_are_accepted_exactly_within_their_ranges",
                           "test_any_bytes_are_a_specimen_or_an_input_error"},
    "test_provenance.py": {"test_no_git_is_no_failure"},
    "test_rundir.py": {"test_a_campaign_into_a_single_runs_directory_is_refused",
                       "test_a_campaign_keeps_a_finished_run_of_other_settings_unless_overwrite",
                       "test_a_finished_run_is_kept_unless_overwrite", "test_an_empty_out_is_refused",
                       "test_an_unfinished_run_is_refused_and_resume_is_suggested",
                       "test_the_lock_is_reentrant_in_a_thread_and_exclusive_across_threads",
                       "test_without_flock_the_pid_in_the_lock_file_decides"},
    "test_schema.py": {"test_column_constants_are_the_kernels_layout", "test_data_modules_do_not_import_the_kernels",
                       "test_docs_table_is_the_schema", "test_f32_is_refused_with_the_reason",
                       "test_memory_report_is_the_declaration"},
    "test_softening.py": {"test_mode_I_force_opening_curve_and_fracture_energy",
                          "test_mode_II_force_slip_curve_cohesion_and_friction_energies",
                          "test_mixed_mode_spends_the_energies_by_the_linear_rule",
                          "test_zero_or_small_fracture_energy_is_the_brittle_law",
                          "test_unloading_is_elastic_and_reclosing_pushes_from_the_reference",
                          "test_compressive_cap_bounds_the_friction_term_of_intact_points",
                          "test_slit_fraction_is_as_asked_and_seeded", "test_gapped_bonds_left_wholly_unbonded_as_asked",
                          "test_readers_of_point_states_do_not_count_slits_or_softening_points_as_cracks",
                          "test_material_refuses_bad_softening_parameters"},
    "test_stability.py": {"test_exact_critical_step_is_above_the_automatic_bound",
                          "test_pair_stiffness_matches_the_closed_forms", "test_dt_safety_outside_0_1_is_refused",
                          "test_suite_writes_json_and_markdown"},
    "test_study.py": {"test_plan_has_reference_first_and_no_precision_knob",
                      "test_plan_runs_adaptive_loading_at_every_studied_rate_beside_the_fixed_base",
                      "test_recommend_picks_the_fastest_within_tolerance",
                      "test_each_knob_is_measured_against_its_own_reference_and_the_layout_is_a_model_choice",
                      "test_result_reports_the_study_bound_for_its_settings", "test_study_knob_options_are_validated",
                      "test_study_knob_options_set_the_plan", "test_a_coarse_run_takes_the_bound_of_the_coarse_study"},
    "test_walls.py": {"test_bounded_panel_only_touches_particles_in_front_of_it",
                      "test_servo_wall_holds_its_target_for_soft_and_stiff_contacts"},
}


@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(config, items):
    for item in items:
        names = FAST.get(item.path.name)
        if names is None:
            continue
        if names != "*":
            missing = sorted(n for n in names if not hasattr(item.module, n))
            if missing:
                raise pytest.UsageError(f"tests/conftest.py FAST lists {', '.join(missing)}, "
                                        f"not in {item.path.name}")
        if names == "*" or getattr(item, "originalname", item.name) in names:
            item.add_marker(pytest.mark.fast)
