#!/usr/bin/env bash
# The C++ tests and a selection of the Python tests under AddressSanitizer and
# UndefinedBehaviorSanitizer: a build with -fsanitize=address,undefined in build-sanitize/ (apart
# from build/), the Python interpreter run with the ASan runtime preloaded. Any invalid memory
# access or undefined behaviour fails the run. Expects scripts/setup.sh to have installed the
# build tools. Run it before resolving anything that touches C++; .ci/run runs it too.
#
#   bash tests/sanitize.sh            the C++ tests and the selection below
#   bash tests/sanitize.sh --all      the C++ tests and the whole Python suite, for a developer
#                                     (not timed; test_results_safety.py alone took 10.5
#                                     minutes here, and the protocol and sweep tests run
#                                     the same kind of small-tablet stages)
#   bash tests/sanitize.sh [--all] ARGS...   ARGS go to pytest too (-x, -k EXPR, --durations=20)
#
# Measured 2026-12-19 on the 2-core machine, beside two niced simulations and another engineer's
# builds: the build 5:35 from scratch (2-4 minutes after C++ edits), ctest 0:03, the selection's
# pytest 3:24 (172 tests; about 2 minutes in the normal build on that machine that day).
#
# Why a selection (issue 24): the whole Python suite under the sanitizers took 23 of CI's 37
# minutes on a slow day, against a 30-minute budget, and it grows with every issue. Here a small
# scene's step is about 25 times slower (64 particles: 8.6 -> 230 us), so the long engine runs
# cost most. A sanitizer reports a bad access or undefined behaviour when the code that does it
# runs; the physics and protocol tests run the same kernels, threads, walls, healing and collider
# as the short runs below, for minutes and on larger scenes, and add time rather than code
# reached. So this pass runs every test whose point is memory or run safety, the bindings and
# the state files, and one short run of each engine path; the rest run in the normal pass
# (tests/run_all.sh), which checks their physics.
#
# A node id below that no longer names a test fails the run: rename it here with the test. A file
# not yet in the tree (one being written) is skipped with a note. A new test file belongs in
# SELECTED or in EXCLUDED, with its reason; one in neither is named before the tests run.
set -euo pipefail
cd "$(dirname "$0")/.."
build=build-sanitize
T=tests/python

SELECTED=(
  # Bindings and numpy views: views held across runs, rebuilds, add_spheres and the scene's end,
  # read-only contact snapshots, and a seeded random walk through the whole public API (1500
  # calls: adds, runs on 1-2 threads with frequent rebuilds, view writes, save/load, engine-list
  # edits, refused calls) -- use-after-free and out-of-bounds in the binding layer.
  $T/test_memory_safety.py
  $T/test_spatial_order.py::test_views_stay_live_across_runs_in_spatial_order
  # The Python face of every C++ class: field tables, type and range checks that must leave the
  # object as it was, reprs, docstrings, the law tester's numpy in and out, recorder columns --
  # conversions at the C++/Python border.
  $T/test_parameters.py
  $T/test_user_messages.py
  $T/test_lawtester.py
  # State files: the loader reads bytes it cannot trust (truncated, corrupt, another version,
  # impossible structure, fields by name, format 1), and a save mid-run must resume exactly --
  # reads past a buffer, bad sizes and indices taken from a file.
  $T/test_engine_inputs.py
  $T/test_state_compat.py
  $T/test_engine_determinism.py::test_save_and_resume_is_bit_identical
  # Run safety: runs stopped by an unstable state, an exception in a callback, Ctrl-C or an edit
  # inside a run must leave consistent memory and release every thread, in every kind of team
  # (test_team.py, in child processes); indices and box axes are bounds-checked.
  $T/test_run_safety.py
  $T/test_team.py
  $T/test_engine_determinism.py::test_an_error_in_a_callback_ends_a_threaded_run_cleanly
  # One short run of each engine path (each a few hundred steps):
  # - every kernel specialisation (no adhesion/no friction, friction only, adhesion only) and
  #   the general kernel, on the periodic packing;
  $T/test_engine_determinism.py::test_specialised_kernels_give_the_numbers_of_the_general_one
  # - the vectorised one-thread pair loop, a vector register's width of pairs at a time (lanes
  #   staged and written back, the last batch padded), 4 materials, specialised and general,
  #   with healing;
  $T/test_engine_determinism.py::test_the_vectorised_pair_loop_gives_the_numbers_of_the_one_pair_at_a_time_loop
  # - 2 and 3 threads, re-planned at a rebuild every step (3: a thread that both produces and
  #   takes in cross entries), and the shares rebalanced across re-plans;
  $T/test_engine_determinism.py::test_threads_keep_the_numbers_through_rebuilds_every_step
  $T/test_engine_determinism.py::test_rebalancing_works_with_a_rebuild_every_few_steps
  # - walls: pressure-controlled and prescribed motion, with wall adhesion, a recorder, 1-3 threads;
  $T/test_engine_determinism.py::test_walls_and_recorders_give_the_same_numbers_on_every_thread_count
  $T/test_engine_walls.py::test_sphere_under_a_pressure_wall_reaches_the_analytic_equilibrium
  $T/test_engine_walls.py::test_prescribed_motion_follows_its_schedule
  # - healing: detection on constructed states, preemptive, walls, and a packing on 1-3 threads
  #   and across a save;
  $T/test_healing.py::test_tension_and_separating_heals_both_particles
  $T/test_healing.py::test_wall_contacts_never_heal
  $T/test_healing.py::test_preemptive_healing_gives_every_particle_k_sh
  $T/test_healing.py::test_healing_is_identical_for_any_thread_count_and_across_a_save
  # - the collider: contact history carried across a rebuild every step; periodic cells of 2 to 4
  #   collider cells per axis (images across every face, edge and corner), positions drifted by
  #   a thousand cells, an open and a walled grid, builds shared by 3 threads;
  $T/test_engine_determinism.py::test_history_survives_neighbour_list_rebuilds
  $T/test_collider.py::test_a_cell_of_two_or_three_collider_cells_per_axis_finds_each_image_once
  $T/test_collider.py::test_positions_drifted_by_whole_cells_give_the_same_pairs
  $T/test_collider.py::test_a_scene_without_a_periodic_cell_lists_every_pair_within_reach
  "$T/test_collider.py::test_builds_inside_a_run_shared_by_threads_list_every_pair_within_reach[3]"
  # - the spatial order: a shuffled walled scene, and the order made afresh inside a run on 2
  #   threads (every particle array permuted mid-run).
  $T/test_spatial_order.py::test_a_shuffled_walled_scene_gives_the_numbers_of_the_sorted_one
  $T/test_spatial_order.py::test_the_order_made_afresh_inside_a_run_changes_no_number
  # - the batched wall contacts on 1 and 2 threads (adhesive, frictional, pressure-driven);
  $T/test_engine_determinism.py::test_the_vectorised_wall_contacts_give_the_numbers_of_the_one_at_a_time_loop
  # - the contact table (Scene.contact_forces: pairs, periodic images, walls) against the step;
  $T/test_contact_forces.py::test_the_table_holds_the_forces_the_next_step_applies
  # - state files with lying counts, lengths and sizes (the header parsed and bounded before
  #   anything is allocated; the devices-and-pipes test limits the address space, which ASan's
  #   shadow memory cannot live with: normal pass only);
  $T/test_robustness.py::test_a_lying_count_is_refused_before_anything_is_allocated
  $T/test_robustness.py::test_a_lying_array_length_or_body_size_is_refused
  # - the extreme contacts: kc up to 1e6 at the paper's Δt, k1 close to k2, radii at the
  #   cut-offs, an overlap three times δ*, a run forced above the bound.
  $T/test_stability.py::test_collision_matches_the_analytic_restitution_at_the_paper_s_dt
  $T/test_stability.py::test_an_overlap_far_past_delta_star_leaves_at_the_limit_branch_speed
  $T/test_stability.py::test_the_bound_is_sharp_for_one_contact_and_above_it_is_refused
  # - the contact network's bound (NetworkBound.cpp): refused at the start, stopped mid-run, and
  #   against numpy on the paper-size tablet;
  $T/test_stability.py::test_a_dt_above_the_network_s_bound_is_refused_at_the_start
  $T/test_stability.py::test_a_network_that_stiffens_past_dt_during_a_run_stops_it_loudly
  $T/test_stability.py::test_the_network_bound_is_the_same_by_the_engine_and_by_numpy
  # - the energy balance (EnergyTracker, the loop's per-contact records): pairs with spins and
  #   sliding, walls in both modes, a saved and resumed run, and a tablet on 1 and 2 threads
  #   (the records of the cross entries).
  $T/test_energy.py::test_a_linear_spring_and_its_dashpot_close_to_rounding
  $T/test_energy.py::test_the_residual_at_the_law_s_kinks_falls_as_dt_squared
  $T/test_energy.py::test_the_walls_work_goes_into_the_balance
  $T/test_energy.py::test_a_run_split_and_saved_midway_accumulates_the_same_totals
  $T/test_energy.py::test_tracking_leaves_the_run_bit_identical_on_any_thread_count
)

# Not run here, and why. The files named in SELECTED leave their other tests to the normal pass
# for the same reason as the first line: physics checked over long runs of paths selected above.
EXCLUDED=(
  # Physics and protocol: conservation, restitution, wall equilibria and compaction, the healing
  # intensity, bit-identity over long runs, the tablet protocol and its scripts (the README and
  # doc/ examples include doc/protocol.md's, 14 s normal). Minutes under the sanitizers over the
  # same kernels, threads, walls, healing and collider as the short runs above.
  $T/test_engine_conservation.py
  $T/test_restitution.py
  $T/test_protocol.py
  $T/test_docs.py
  # YADE cross-checks and examples, the installed package: they run YADE (not instrumented) or
  # check the installed build, not build-sanitize (test_install skips itself under it).
  $T/test_yade.py
  $T/test_yade_crosscheck.py
  $T/test_yade_examples.py
  $T/test_install.py
  # Results folders, tablets and sweeps: the protocol's Python over small tablets it prepares
  # and compresses. test_results_safety.py's module fixture prepares two, 20 s in the normal
  # build but 8 minutes here (a small scene's step is about 25 times slower under the
  # sanitizers): 10.5 of this pass's 13 minutes when it was selected (2026-12-19).
  # test_sweep.py takes 2.5 minutes in the normal build. What they check (folders kept, JSON,
  # resumption, refusals) is Python, over the engine paths selected above.
  $T/test_results_safety.py
  $T/test_sweep.py
  # The same for the kill -9 resumptions (real processes, each a preparation or compression:
  # minutes here) and the accuracy-cost study's toy run.
  $T/test_kill_resume.py
  $T/test_studies.py
  # Pure Python: atomic result files; the VTK writer and reader (over the views that
  # test_memory_safety.py walks). Nothing compiled runs that the selection does not run.
  $T/test_io.py
  $T/test_vtk.py
)

all=0
if [[ "${1:-}" == "--all" ]]; then
  all=1
  shift
fi

# Each stage's wall time: printed, and appended to $HEALDEM_STAGE_TIMES for .ci/run's summary.
STAGE_PREFIX=sanitize
source tests/stage_time.sh

# -O1 -g1: the optimisation ASan is meant for, and line tables for the reports' stack traces.
# (Until 2026-12-19 RelWithDebInfo's -O2 -g came after CMAKE_CXX_FLAGS' -O1 and won. -O1 -g1
# compiled the two largest files, InteractionLoop.cpp and bind_scene.cpp, in 170 and 124 s
# against 301 and 177 s, side by side; a small scene's step is about 13 % slower.)
build_sanitized() {
  local flags="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
  cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" \
        -DPython_EXECUTABLE=/usr/bin/python3 \
        -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
        -DCMAKE_SHARED_LINKER_FLAGS="-fsanitize=address,undefined" \
        -DCMAKE_INTERPROCEDURAL_OPTIMIZATION=OFF >/dev/null &&
    cmake --build "$build" -j"$(nproc)"
}

export UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
# Python itself is not instrumented and keeps memory until exit: leaks are not ours to report.
export ASAN_OPTIONS=detect_leaks=0:abort_on_error=1

sanitized_pytest() {
  # The ASan runtime first, and libstdc++ with it: ASan finds the C++ runtime's __cxa_throw when
  # it starts, and Python itself does not load libstdc++.
  HEALDEM_BUILD_DIR="$PWD/$build" \
    LD_PRELOAD="$(g++ -print-file-name=libasan.so) $(g++ -print-file-name=libstdc++.so)" \
    /usr/bin/python3 -m pytest -q -p no:cacheprovider "$@"
}

targets=()
if ((all)); then
  targets=("$T")
else
  for t in "${SELECTED[@]}"; do
    if [[ -f "${t%%::*}" ]]; then
      targets+=("$t")
    else
      echo "sanitize: ${t%%::*} is not in this tree yet; skipped"
    fi
  done
fi

# Test files in neither list: say so, so that someone decides where they belong.
for f in "$T"/test_*.py; do
  listed=$all
  for t in "${SELECTED[@]}" "${EXCLUDED[@]}"; do
    [[ "${t%%::*}" == "$f" ]] && listed=1 && break
  done
  ((listed)) || echo "sanitize: note: $f is neither selected nor excluded in tests/sanitize.sh"
done

stage "sanitizer build" build_sanitized
stage "sanitizer ctest" ctest --test-dir "$build" --output-on-failure
stage "sanitizer pytest" sanitized_pytest "${targets[@]}" "$@"
