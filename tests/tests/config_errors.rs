//! Bad configs: one clear error naming the key and what is allowed, exit
//! code 2, no panic, from both `slurry check` and `slurry run`.

use slurry_tests::*;

/// (what, TOML, key the message must name)
const CASES: &[(&str, &str, &str)] = &[
    ("unknown key", "[particles]\ndiametre = 1e-6\n", "diametre"),
    ("unknown table", "[partikles]\ncount = 3\n", "partikles"),
    ("wrong type", "[shear]\nrate = \"fast\"\n", "shear.rate"),
    (
        "negative size",
        "[domain]\nsize = [-5e-6, 5e-6, 5e-6]\n",
        "domain.size[0]",
    ),
    (
        "zero cells",
        "[domain]\ncells = [0, 40, 40]\n",
        "domain.cells",
    ),
    (
        "restitution above 1",
        "[contact]\nnormal_restitution = 1.5\n",
        "contact.normal_restitution",
    ),
    (
        "phi above packing",
        "[particles]\nvolume_fraction = 0.7\n",
        "particles.volume_fraction",
    ),
    (
        "particle too small for the grid",
        "[particles]\ndiameter = 0.2e-6\n",
        "particles.diameter",
    ),
    (
        "particle larger than the box",
        "[particles]\ndiameter = 4e-6\n",
        "particles.diameter",
    ),
    (
        "dt above the stability bound",
        "[time]\nsubcycles = 500\n",
        "time.subcycles",
    ),
    (
        "particle step above the contact bound",
        "[particles]\ndiameter = 0.27e-6\n[domain]\nsize = [1.5e-6, 1.5e-6, 1.5e-6]\ncells = [24, 24, 24]\n",
        "time.dt_particle",
    ),
    (
        "negative lag correction",
        "[coupling]\nscheme = \"parallel\"\nlag_drag_factor = -1.0\n",
        "coupling.lag_drag_factor",
    ),
    (
        "empty aggregates",
        "[particles]\narrangement = \"block\"\naggregate_size = 0\n",
        "particles.aggregate_size",
    ),
    (
        "immobile threshold above the shear rate",
        "[rheology]\nimmobile_threshold = 2.0\n",
        "rheology.immobile_threshold",
    ),
    (
        "unknown start-up rule",
        "[rheology]\nstartup = \"guess\"\n",
        "rheology.startup",
    ),
    (
        "bad subcycles",
        "[time]\nsubcycles = \"sometimes\"\n",
        "time.subcycles",
    ),
    ("not TOML", "[domain\nsize = 1\n", "TOML"),
    (
        "overlapping list",
        "[particles]\narrangement = \"list\"\npositions = [[1e-6, 2e-6, 1e-6], [1.1e-6, 2e-6, 1e-6]]\n",
        "particles.positions[1]",
    ),
    (
        "particle outside the domain",
        "[particles]\narrangement = \"list\"\npositions = [[1e-6, 6e-6, 1e-6]]\n",
        "particles.positions[0][1]",
    ),
    (
        "fluid.density NaN",
        "[fluid]\ndensity = nan\n",
        "fluid.density",
    ),
    (
        "fluid.density infinite",
        "[fluid]\ndensity = inf\n",
        "fluid.density",
    ),
    (
        "fluid.density minus infinity",
        "[fluid]\ndensity = -inf\n",
        "fluid.density",
    ),
    (
        "fluid.density a string",
        "[fluid]\ndensity = \"1.0\"\n",
        "fluid.density",
    ),
    (
        "fluid.density an array",
        "[fluid]\ndensity = [1.0]\n",
        "fluid.density",
    ),
    (
        "fluid.viscosity NaN",
        "[fluid]\nviscosity = nan\n",
        "fluid.viscosity",
    ),
    (
        "fluid.viscosity infinite",
        "[fluid]\nviscosity = inf\n",
        "fluid.viscosity",
    ),
    (
        "fluid.viscosity minus infinity",
        "[fluid]\nviscosity = -inf\n",
        "fluid.viscosity",
    ),
    (
        "fluid.viscosity a string",
        "[fluid]\nviscosity = \"1.0\"\n",
        "fluid.viscosity",
    ),
    (
        "fluid.viscosity an array",
        "[fluid]\nviscosity = [1.0]\n",
        "fluid.viscosity",
    ),
    ("shear.rate NaN", "[shear]\nrate = nan\n", "shear.rate"),
    ("shear.rate infinite", "[shear]\nrate = inf\n", "shear.rate"),
    (
        "shear.rate minus infinity",
        "[shear]\nrate = -inf\n",
        "shear.rate",
    ),
    (
        "shear.rate a string",
        "[shear]\nrate = \"1.0\"\n",
        "shear.rate",
    ),
    (
        "shear.rate an array",
        "[shear]\nrate = [1.0]\n",
        "shear.rate",
    ),
    (
        "particles.diameter NaN",
        "[particles]\ndiameter = nan\n",
        "particles.diameter",
    ),
    (
        "particles.diameter infinite",
        "[particles]\ndiameter = inf\n",
        "particles.diameter",
    ),
    (
        "particles.diameter minus infinity",
        "[particles]\ndiameter = -inf\n",
        "particles.diameter",
    ),
    (
        "particles.diameter a string",
        "[particles]\ndiameter = \"1.0\"\n",
        "particles.diameter",
    ),
    (
        "particles.diameter an array",
        "[particles]\ndiameter = [1.0]\n",
        "particles.diameter",
    ),
    (
        "particles.density NaN",
        "[particles]\ndensity = nan\n",
        "particles.density",
    ),
    (
        "particles.density infinite",
        "[particles]\ndensity = inf\n",
        "particles.density",
    ),
    (
        "particles.density minus infinity",
        "[particles]\ndensity = -inf\n",
        "particles.density",
    ),
    (
        "particles.density a string",
        "[particles]\ndensity = \"1.0\"\n",
        "particles.density",
    ),
    (
        "particles.density an array",
        "[particles]\ndensity = [1.0]\n",
        "particles.density",
    ),
    (
        "contact.normal_stiffness NaN",
        "[contact]\nnormal_stiffness = nan\n",
        "contact.normal_stiffness",
    ),
    (
        "contact.normal_stiffness infinite",
        "[contact]\nnormal_stiffness = inf\n",
        "contact.normal_stiffness",
    ),
    (
        "contact.normal_stiffness minus infinity",
        "[contact]\nnormal_stiffness = -inf\n",
        "contact.normal_stiffness",
    ),
    (
        "contact.normal_stiffness a string",
        "[contact]\nnormal_stiffness = \"1.0\"\n",
        "contact.normal_stiffness",
    ),
    (
        "contact.normal_stiffness an array",
        "[contact]\nnormal_stiffness = [1.0]\n",
        "contact.normal_stiffness",
    ),
    (
        "contact.tangential_stiffness NaN",
        "[contact]\ntangential_stiffness = nan\n",
        "contact.tangential_stiffness",
    ),
    (
        "contact.tangential_stiffness infinite",
        "[contact]\ntangential_stiffness = inf\n",
        "contact.tangential_stiffness",
    ),
    (
        "contact.tangential_stiffness minus infinity",
        "[contact]\ntangential_stiffness = -inf\n",
        "contact.tangential_stiffness",
    ),
    (
        "contact.tangential_stiffness a string",
        "[contact]\ntangential_stiffness = \"1.0\"\n",
        "contact.tangential_stiffness",
    ),
    (
        "contact.tangential_stiffness an array",
        "[contact]\ntangential_stiffness = [1.0]\n",
        "contact.tangential_stiffness",
    ),
    (
        "contact.normal_restitution NaN",
        "[contact]\nnormal_restitution = nan\n",
        "contact.normal_restitution",
    ),
    (
        "contact.normal_restitution infinite",
        "[contact]\nnormal_restitution = inf\n",
        "contact.normal_restitution",
    ),
    (
        "contact.normal_restitution minus infinity",
        "[contact]\nnormal_restitution = -inf\n",
        "contact.normal_restitution",
    ),
    (
        "contact.normal_restitution a string",
        "[contact]\nnormal_restitution = \"1.0\"\n",
        "contact.normal_restitution",
    ),
    (
        "contact.normal_restitution an array",
        "[contact]\nnormal_restitution = [1.0]\n",
        "contact.normal_restitution",
    ),
    (
        "contact.tangential_restitution NaN",
        "[contact]\ntangential_restitution = nan\n",
        "contact.tangential_restitution",
    ),
    (
        "contact.tangential_restitution infinite",
        "[contact]\ntangential_restitution = inf\n",
        "contact.tangential_restitution",
    ),
    (
        "contact.tangential_restitution minus infinity",
        "[contact]\ntangential_restitution = -inf\n",
        "contact.tangential_restitution",
    ),
    (
        "contact.tangential_restitution a string",
        "[contact]\ntangential_restitution = \"1.0\"\n",
        "contact.tangential_restitution",
    ),
    (
        "contact.tangential_restitution an array",
        "[contact]\ntangential_restitution = [1.0]\n",
        "contact.tangential_restitution",
    ),
    (
        "contact.friction NaN",
        "[contact]\nfriction = nan\n",
        "contact.friction",
    ),
    (
        "contact.friction infinite",
        "[contact]\nfriction = inf\n",
        "contact.friction",
    ),
    (
        "contact.friction minus infinity",
        "[contact]\nfriction = -inf\n",
        "contact.friction",
    ),
    (
        "contact.friction a string",
        "[contact]\nfriction = \"1.0\"\n",
        "contact.friction",
    ),
    (
        "contact.friction an array",
        "[contact]\nfriction = [1.0]\n",
        "contact.friction",
    ),
    (
        "contact.coordination_gap NaN",
        "[contact]\ncoordination_gap = nan\n",
        "contact.coordination_gap",
    ),
    (
        "contact.coordination_gap infinite",
        "[contact]\ncoordination_gap = inf\n",
        "contact.coordination_gap",
    ),
    (
        "contact.coordination_gap minus infinity",
        "[contact]\ncoordination_gap = -inf\n",
        "contact.coordination_gap",
    ),
    (
        "contact.coordination_gap a string",
        "[contact]\ncoordination_gap = \"1.0\"\n",
        "contact.coordination_gap",
    ),
    (
        "contact.coordination_gap an array",
        "[contact]\ncoordination_gap = [1.0]\n",
        "contact.coordination_gap",
    ),
    (
        "dlvo.hamaker NaN",
        "[dlvo]\nhamaker = nan\n",
        "dlvo.hamaker",
    ),
    (
        "dlvo.hamaker infinite",
        "[dlvo]\nhamaker = inf\n",
        "dlvo.hamaker",
    ),
    (
        "dlvo.hamaker minus infinity",
        "[dlvo]\nhamaker = -inf\n",
        "dlvo.hamaker",
    ),
    (
        "dlvo.hamaker a string",
        "[dlvo]\nhamaker = \"1.0\"\n",
        "dlvo.hamaker",
    ),
    (
        "dlvo.hamaker an array",
        "[dlvo]\nhamaker = [1.0]\n",
        "dlvo.hamaker",
    ),
    (
        "dlvo.zeta_potential NaN",
        "[dlvo]\nzeta_potential = nan\n",
        "dlvo.zeta_potential",
    ),
    (
        "dlvo.zeta_potential infinite",
        "[dlvo]\nzeta_potential = inf\n",
        "dlvo.zeta_potential",
    ),
    (
        "dlvo.zeta_potential minus infinity",
        "[dlvo]\nzeta_potential = -inf\n",
        "dlvo.zeta_potential",
    ),
    (
        "dlvo.zeta_potential a string",
        "[dlvo]\nzeta_potential = \"1.0\"\n",
        "dlvo.zeta_potential",
    ),
    (
        "dlvo.zeta_potential an array",
        "[dlvo]\nzeta_potential = [1.0]\n",
        "dlvo.zeta_potential",
    ),
    (
        "dlvo.ionic_strength NaN",
        "[dlvo]\nionic_strength = nan\n",
        "dlvo.ionic_strength",
    ),
    (
        "dlvo.ionic_strength infinite",
        "[dlvo]\nionic_strength = inf\n",
        "dlvo.ionic_strength",
    ),
    (
        "dlvo.ionic_strength minus infinity",
        "[dlvo]\nionic_strength = -inf\n",
        "dlvo.ionic_strength",
    ),
    (
        "dlvo.ionic_strength a string",
        "[dlvo]\nionic_strength = \"1.0\"\n",
        "dlvo.ionic_strength",
    ),
    (
        "dlvo.ionic_strength an array",
        "[dlvo]\nionic_strength = [1.0]\n",
        "dlvo.ionic_strength",
    ),
    (
        "dlvo.relative_permittivity NaN",
        "[dlvo]\nrelative_permittivity = nan\n",
        "dlvo.relative_permittivity",
    ),
    (
        "dlvo.relative_permittivity infinite",
        "[dlvo]\nrelative_permittivity = inf\n",
        "dlvo.relative_permittivity",
    ),
    (
        "dlvo.relative_permittivity minus infinity",
        "[dlvo]\nrelative_permittivity = -inf\n",
        "dlvo.relative_permittivity",
    ),
    (
        "dlvo.relative_permittivity a string",
        "[dlvo]\nrelative_permittivity = \"1.0\"\n",
        "dlvo.relative_permittivity",
    ),
    (
        "dlvo.relative_permittivity an array",
        "[dlvo]\nrelative_permittivity = [1.0]\n",
        "dlvo.relative_permittivity",
    ),
    (
        "dlvo.temperature NaN",
        "[dlvo]\ntemperature = nan\n",
        "dlvo.temperature",
    ),
    (
        "dlvo.temperature infinite",
        "[dlvo]\ntemperature = inf\n",
        "dlvo.temperature",
    ),
    (
        "dlvo.temperature minus infinity",
        "[dlvo]\ntemperature = -inf\n",
        "dlvo.temperature",
    ),
    (
        "dlvo.temperature a string",
        "[dlvo]\ntemperature = \"1.0\"\n",
        "dlvo.temperature",
    ),
    (
        "dlvo.temperature an array",
        "[dlvo]\ntemperature = [1.0]\n",
        "dlvo.temperature",
    ),
    (
        "dlvo.min_gap NaN",
        "[dlvo]\nmin_gap = nan\n",
        "dlvo.min_gap",
    ),
    (
        "dlvo.min_gap infinite",
        "[dlvo]\nmin_gap = inf\n",
        "dlvo.min_gap",
    ),
    (
        "dlvo.min_gap minus infinity",
        "[dlvo]\nmin_gap = -inf\n",
        "dlvo.min_gap",
    ),
    (
        "dlvo.min_gap a string",
        "[dlvo]\nmin_gap = \"1.0\"\n",
        "dlvo.min_gap",
    ),
    (
        "dlvo.min_gap an array",
        "[dlvo]\nmin_gap = [1.0]\n",
        "dlvo.min_gap",
    ),
    (
        "particles.clearance negative",
        "[particles]\nclearance = -1e-9\n",
        "particles.clearance",
    ),
    (
        "particles.clearance above a radius",
        "[particles]\nclearance = 1e-6\n",
        "particles.clearance",
    ),
    (
        "particles.clearance a word",
        "[particles]\nclearance = \"wide\"\n",
        "particles.clearance",
    ),
    (
        "particles.clearance with aggregates",
        "[particles]\narrangement = \"chain\"\nclearance = 2e-8\n",
        "particles.clearance",
    ),
    (
        "dlvo.evaluate_every zero",
        "[dlvo]\nevaluate_every = 0\n",
        "dlvo.evaluate_every",
    ),
    (
        "dlvo.evaluate_every a fraction",
        "[dlvo]\nevaluate_every = 2.5\n",
        "dlvo.evaluate_every",
    ),
    (
        "dlvo.evaluate_every a word",
        "[dlvo]\nevaluate_every = \"often\"\n",
        "dlvo.evaluate_every",
    ),
    (
        "dlvo.evaluate_every past a third of the contact period",
        "[dlvo]\nevaluate_every = 9\n",
        "dlvo.evaluate_every",
    ),
    (
        "dlvo.cutoff_tolerance NaN",
        "[dlvo]\ncutoff_tolerance = nan\n",
        "dlvo.cutoff_tolerance",
    ),
    (
        "dlvo.cutoff_tolerance infinite",
        "[dlvo]\ncutoff_tolerance = inf\n",
        "dlvo.cutoff_tolerance",
    ),
    (
        "dlvo.cutoff_tolerance minus infinity",
        "[dlvo]\ncutoff_tolerance = -inf\n",
        "dlvo.cutoff_tolerance",
    ),
    (
        "dlvo.cutoff_tolerance a string",
        "[dlvo]\ncutoff_tolerance = \"1.0\"\n",
        "dlvo.cutoff_tolerance",
    ),
    (
        "dlvo.cutoff_tolerance an array",
        "[dlvo]\ncutoff_tolerance = [1.0]\n",
        "dlvo.cutoff_tolerance",
    ),
    (
        "time.dt_particle NaN",
        "[time]\ndt_particle = nan\n",
        "time.dt_particle",
    ),
    (
        "time.dt_particle infinite",
        "[time]\ndt_particle = inf\n",
        "time.dt_particle",
    ),
    (
        "time.dt_particle minus infinity",
        "[time]\ndt_particle = -inf\n",
        "time.dt_particle",
    ),
    (
        "time.dt_particle a string",
        "[time]\ndt_particle = \"1.0\"\n",
        "time.dt_particle",
    ),
    (
        "time.dt_particle an array",
        "[time]\ndt_particle = [1.0]\n",
        "time.dt_particle",
    ),
    (
        "time.duration_strain NaN",
        "[time]\nduration_strain = nan\n",
        "time.duration_strain",
    ),
    (
        "time.duration_strain infinite",
        "[time]\nduration_strain = inf\n",
        "time.duration_strain",
    ),
    (
        "time.duration_strain minus infinity",
        "[time]\nduration_strain = -inf\n",
        "time.duration_strain",
    ),
    (
        "time.duration_strain a string",
        "[time]\nduration_strain = \"1.0\"\n",
        "time.duration_strain",
    ),
    (
        "time.duration_strain an array",
        "[time]\nduration_strain = [1.0]\n",
        "time.duration_strain",
    ),
    (
        "time.average_from_strain NaN",
        "[time]\naverage_from_strain = nan\n",
        "time.average_from_strain",
    ),
    (
        "time.average_from_strain infinite",
        "[time]\naverage_from_strain = inf\n",
        "time.average_from_strain",
    ),
    (
        "time.average_from_strain minus infinity",
        "[time]\naverage_from_strain = -inf\n",
        "time.average_from_strain",
    ),
    (
        "time.average_from_strain a string",
        "[time]\naverage_from_strain = \"1.0\"\n",
        "time.average_from_strain",
    ),
    (
        "time.average_from_strain an array",
        "[time]\naverage_from_strain = [1.0]\n",
        "time.average_from_strain",
    ),
    (
        "coupling.connect_timeout_s NaN",
        "[coupling]\nconnect_timeout_s = nan\n",
        "coupling.connect_timeout_s",
    ),
    (
        "coupling.connect_timeout_s infinite",
        "[coupling]\nconnect_timeout_s = inf\n",
        "coupling.connect_timeout_s",
    ),
    (
        "coupling.connect_timeout_s minus infinity",
        "[coupling]\nconnect_timeout_s = -inf\n",
        "coupling.connect_timeout_s",
    ),
    (
        "coupling.connect_timeout_s a string",
        "[coupling]\nconnect_timeout_s = \"1.0\"\n",
        "coupling.connect_timeout_s",
    ),
    (
        "coupling.connect_timeout_s an array",
        "[coupling]\nconnect_timeout_s = [1.0]\n",
        "coupling.connect_timeout_s",
    ),
    (
        "coupling.step_timeout_s NaN",
        "[coupling]\nstep_timeout_s = nan\n",
        "coupling.step_timeout_s",
    ),
    (
        "coupling.step_timeout_s infinite",
        "[coupling]\nstep_timeout_s = inf\n",
        "coupling.step_timeout_s",
    ),
    (
        "coupling.step_timeout_s minus infinity",
        "[coupling]\nstep_timeout_s = -inf\n",
        "coupling.step_timeout_s",
    ),
    (
        "coupling.step_timeout_s a string",
        "[coupling]\nstep_timeout_s = \"1.0\"\n",
        "coupling.step_timeout_s",
    ),
    (
        "coupling.step_timeout_s an array",
        "[coupling]\nstep_timeout_s = [1.0]\n",
        "coupling.step_timeout_s",
    ),
    (
        "rheology.immobile_threshold NaN",
        "[rheology]\nimmobile_threshold = nan\n",
        "rheology.immobile_threshold",
    ),
    (
        "rheology.immobile_threshold infinite",
        "[rheology]\nimmobile_threshold = inf\n",
        "rheology.immobile_threshold",
    ),
    (
        "rheology.immobile_threshold minus infinity",
        "[rheology]\nimmobile_threshold = -inf\n",
        "rheology.immobile_threshold",
    ),
    (
        "rheology.immobile_threshold a string",
        "[rheology]\nimmobile_threshold = \"1.0\"\n",
        "rheology.immobile_threshold",
    ),
    (
        "rheology.immobile_threshold an array",
        "[rheology]\nimmobile_threshold = [1.0]\n",
        "rheology.immobile_threshold",
    ),
    (
        "fluid.density negative",
        "[fluid]\ndensity = -1.0\n",
        "fluid.density",
    ),
    (
        "fluid.viscosity negative",
        "[fluid]\nviscosity = -1.0\n",
        "fluid.viscosity",
    ),
    (
        "particles.diameter negative",
        "[particles]\ndiameter = -1.0\n",
        "particles.diameter",
    ),
    (
        "particles.density negative",
        "[particles]\ndensity = -1.0\n",
        "particles.density",
    ),
    (
        "contact.normal_stiffness negative",
        "[contact]\nnormal_stiffness = -1.0\n",
        "contact.normal_stiffness",
    ),
    (
        "contact.friction negative",
        "[contact]\nfriction = -1.0\n",
        "contact.friction",
    ),
    (
        "dlvo.hamaker negative",
        "[dlvo]\nhamaker = -1.0\n",
        "dlvo.hamaker",
    ),
    (
        "dlvo.ionic_strength negative",
        "[dlvo]\nionic_strength = -1.0\n",
        "dlvo.ionic_strength",
    ),
    (
        "dlvo.temperature negative",
        "[dlvo]\ntemperature = -1.0\n",
        "dlvo.temperature",
    ),
    (
        "dlvo.min_gap negative",
        "[dlvo]\nmin_gap = -1.0\n",
        "dlvo.min_gap",
    ),
    (
        "time.dt_particle negative",
        "[time]\ndt_particle = -1.0\n",
        "time.dt_particle",
    ),
    (
        "time.duration_strain negative",
        "[time]\nduration_strain = -1.0\n",
        "time.duration_strain",
    ),
    (
        "coupling.step_timeout_s negative",
        "[coupling]\nstep_timeout_s = -1.0\n",
        "coupling.step_timeout_s",
    ),
    (
        "shear.rate negative",
        "[shear]\nrate = -1.0\n",
        "shear.rate",
    ),
    (
        "fluid.density zero",
        "[fluid]\ndensity = 0.0\n",
        "fluid.density",
    ),
    (
        "fluid.viscosity zero",
        "[fluid]\nviscosity = 0.0\n",
        "fluid.viscosity",
    ),
    (
        "particles.diameter zero",
        "[particles]\ndiameter = 0.0\n",
        "particles.diameter",
    ),
    (
        "time.dt_particle zero",
        "[time]\ndt_particle = 0.0\n",
        "time.dt_particle",
    ),
    (
        "dlvo.temperature zero",
        "[dlvo]\ntemperature = 0.0\n",
        "dlvo.temperature",
    ),
    (
        "cells negative",
        "[domain]\ncells = [-4, 40, 40]\n",
        "domain.cells",
    ),
    (
        "cells not integers",
        "[domain]\ncells = [40.5, 40, 40]\n",
        "domain.cells",
    ),
    (
        "cells wrong length",
        "[domain]\ncells = [40, 40]\n",
        "domain.cells",
    ),
    (
        "size wrong length",
        "[domain]\nsize = [5e-6, 5e-6]\n",
        "domain.size",
    ),
    ("size string", "[domain]\nsize = \"big\"\n", "domain.size"),
    (
        "size NaN",
        "[domain]\nsize = [nan, 5e-6, 5e-6]\n",
        "domain.size[0]",
    ),
    (
        "size zero",
        "[domain]\nsize = [5e-6, 0.0, 5e-6]\n",
        "domain.size[1]",
    ),
    (
        "count negative",
        "[particles]\ncount = -3\n",
        "particles.count",
    ),
    (
        "count float",
        "[particles]\ncount = 3.5\n",
        "particles.count",
    ),
    (
        "count huge",
        "[particles]\ncount = 100000000\n",
        "particles.count",
    ),
    (
        "seed negative",
        "[particles]\nseed = -1\n",
        "particles.seed",
    ),
    ("valence zero", "[dlvo]\nvalence = 0\n", "dlvo.valence"),
    ("valence huge", "[dlvo]\nvalence = 100\n", "dlvo.valence"),
    (
        "timeseries_every zero",
        "[output]\ntimeseries_every = 0\n",
        "output.timeseries_every",
    ),
    (
        "subcycles zero",
        "[time]\nsubcycles = 0\n",
        "time.subcycles",
    ),
    (
        "subcycles negative",
        "[time]\nsubcycles = -2\n",
        "time.subcycles",
    ),
    (
        "unknown arrangement",
        "[particles]\narrangement = \"spiral\"\n",
        "particles.arrangement",
    ),
    (
        "unknown motion",
        "[particles]\nmotion = \"wobbly\"\n",
        "particles.motion",
    ),
    (
        "unknown y boundary",
        "[domain]\ny_boundary = \"slippery\"\n",
        "domain.y_boundary",
    ),
    (
        "unknown viscous scheme",
        "[fluid]\nviscous = \"magic\"\n",
        "fluid.viscous",
    ),
    (
        "unknown wait mode",
        "[coupling]\nwait = \"nap\"\n",
        "coupling.wait",
    ),
    (
        "empty fluid program",
        "[coupling]\nfluid_program = \"\"\n",
        "coupling.fluid_program",
    ),
    (
        "fields not bool",
        "[output]\nfields = \"yes\"\n",
        "output.fields",
    ),
    (
        "both phi and count",
        "[particles]\nvolume_fraction = 0.1\ncount = 5\n",
        "particles.count",
    ),
    (
        "both durations",
        "[time]\nduration = 1e-6\nduration_strain = 1.0\n",
        "time.duration",
    ),
    (
        "both snapshot intervals",
        "[output]\nsnapshot_every = 1e-7\nsnapshot_every_strain = 0.1\n",
        "output.snapshot_every",
    ),
    (
        "phi negative",
        "[particles]\nvolume_fraction = -0.1\n",
        "particles.volume_fraction",
    ),
    (
        "phi lattice above packing",
        "[particles]\narrangement = \"lattice\"\nvolume_fraction = 0.6\n",
        "particles.volume_fraction",
    ),
    (
        "aggregate size huge",
        "[particles]\narrangement = \"chain\"\naggregate_size = 5000\n",
        "particles.aggregate_size",
    ),
    (
        "positions without list",
        "[particles]\npositions = [[1e-6, 1e-6, 1e-6]]\n",
        "particles.positions",
    ),
    (
        "velocities count mismatch",
        "[particles]\narrangement = \"list\"\npositions = [[1e-6, 2e-6, 1e-6]]\nvelocities = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]\n",
        "particles.velocities",
    ),
    (
        "position NaN",
        "[particles]\narrangement = \"list\"\npositions = [[nan, 2e-6, 1e-6]]\n",
        "particles.positions[0]",
    ),
    (
        "particle touching a wall",
        "[particles]\narrangement = \"list\"\npositions = [[1e-6, 0.1e-6, 1e-6]]\n",
        "particles.positions[0]",
    ),
    (
        "ibm samples zero",
        "[fluid.ibm]\nalpha_samples = 0\n",
        "fluid.ibm.alpha_samples",
    ),
    (
        "ibm reference negative",
        "[fluid.ibm]\nreference_diffusion_number = -1.0\n",
        "fluid.ibm.reference_diffusion_number",
    ),
    (
        "the fluid's lubrication, gone",
        "[fluid.ibm]\nlubrication = true\n",
        "fluid.ibm.lubrication",
    ),
    (
        "lubrication activation out of range",
        "[lubrication]\nenabled = true\nnormal_activation_cells = 0.0\n",
        "lubrication.normal_activation_cells",
    ),
    (
        "lubrication gap tolerance out of range",
        "[lubrication]\nenabled = true\ngap_tolerance = 0.5\n",
        "lubrication.gap_tolerance",
    ),
    (
        "lubrication pair offset zero",
        "[lubrication]\nenabled = true\npair_normal_offset_cells = 0.0\n",
        "lubrication.pair_normal_offset_cells",
    ),
    (
        "lubrication saturation above activation",
        "[lubrication]\nenabled = true\nmin_gap = 1e-7\n",
        "lubrication.min_gap",
    ),
    (
        "held load with the summed forcing",
        "[coupling]\ndrag_response = 0.0\n",
        "coupling.drag_response",
    ),
    (
        "ibm overlap unknown",
        "[fluid.ibm]\noverlapping_bands = \"average\"\n",
        "fluid.ibm.overlapping_bands",
    ),
    (
        "band refresh beyond half a cell",
        "[fluid.ibm]\nband_refresh_cells = 0.8\n",
        "fluid.ibm.band_refresh_cells",
    ),
    ("unknown ibm key", "[fluid.ibm]\nstrength = 2\n", "strength"),
    (
        "unknown rheology key",
        "[rheology]\nthreshold = 0.1\n",
        "threshold",
    ),
    (
        "shear with periodic y",
        "[domain]\ny_boundary = \"periodic\"\n[shear]\nrate = 1e5\n",
        "shear.rate",
    ),
    (
        "average after the end",
        "[time]\nduration_strain = 0.5\naverage_from_strain = 0.8\n",
        "time.average_from_strain",
    ),
    (
        "number out of f64 range",
        "[shear]\nrate = 1e400\n",
        "shear.rate",
    ),
    (
        "integer out of range",
        "[particles]\nseed = 99999999999999999999999\n",
        "particles.seed",
    ),
    (
        "spin too long",
        "[coupling]\nspin_us = 5000000\n",
        "coupling.spin_us",
    ),
    (
        "zeta above 1 V",
        "[dlvo]\nzeta_potential = 2.0\n",
        "dlvo.zeta_potential",
    ),
    (
        "restitution negative",
        "[contact]\ntangential_restitution = -0.5\n",
        "contact.tangential_restitution",
    ),
    (
        "cells huge",
        "[domain]\ncells = [4000, 4000, 4000]\n",
        "domain.cells",
    ),
];

#[test]
fn bad_configs_are_refused_with_the_key_named() {
    let dir = scratch("bad_configs");
    assert!(CASES.len() >= 100, "{} cases", CASES.len());
    let mut failures = Vec::new();
    for (i, (what, text, key)) in CASES.iter().enumerate() {
        let path = dir.join(format!("bad{i}.toml"));
        std::fs::write(&path, text).unwrap();
        for cmd in ["check", "run"] {
            let out = dir.join(format!("out{i}"));
            let o = slurry(
                &[cmd, path.to_str().unwrap(), "--out", out.to_str().unwrap()]
                    [..if cmd == "check" { 2 } else { 4 }],
            );
            let err = String::from_utf8_lossy(&o.stderr);
            if o.status.code() != Some(2) {
                failures.push(format!("{what} ({cmd}): exit {:?}: {err}", o.status.code()));
            } else if !err.contains(key) {
                failures.push(format!(
                    "{what} ({cmd}): message does not name '{key}': {err}"
                ));
            } else if err.contains("panicked") {
                failures.push(format!("{what} ({cmd}) panicked: {err}"));
            } else if cmd == "run" && out.join("summary.json").exists() {
                failures.push(format!("{what}: a run started"));
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} cases:\n{}",
        failures.len(),
        2 * CASES.len(),
        failures.join("\n")
    );
}

#[test]
fn non_utf8_and_missing_files_are_clear_errors() {
    let dir = scratch("bad_files");
    let path = dir.join("latin1.toml");
    std::fs::write(&path, b"[particles]\n# d\xe9j\xe0\ncount = 3\n").unwrap();
    let o = slurry(&["check", path.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("not UTF-8"));
    let o = slurry(&["check", dir.join("nope.toml").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("cannot read"));
}
