//! Building catch envs from configs, with the hand model and the object catalog loaded once per process and
//! shared by every env built from the same `[env.hand]` file and `[env.objects]` table.

use std::sync::{Arc, Mutex};

use crate::hand::{HandConfig, HandModel};
use crate::objects::{ObjectCatalog, ObjectsConfig, env_mass_inertia};

use super::config::CatchConfig;
use super::env::CatchEnv;
use super::error::{CatchError, CatchResult};

type Cached = (
    Option<std::path::PathBuf>,
    ObjectsConfig,
    Arc<HandModel>,
    Arc<ObjectCatalog>,
);

static CACHE: Mutex<Option<Cached>> = Mutex::new(None);

/// The hand model of `hand` and the catalog of `objects`, loaded on first use and cached (one entry: the last
/// configuration asked for).
pub fn shared_assets(
    hand: &HandConfig,
    objects: &ObjectsConfig,
) -> CatchResult<(Arc<HandModel>, Arc<ObjectCatalog>)> {
    let mut guard = CACHE.lock().unwrap_or_else(|p| p.into_inner());
    if let Some((file, obj, m, c)) = guard.as_ref()
        && *file == hand.hand_file
        && obj == objects
    {
        return Ok((m.clone(), c.clone()));
    }
    let model = Arc::new(HandModel::load(hand.hand_file.as_deref())?);
    let catalog = Arc::new(ObjectCatalog::load(objects)?);
    *guard = Some((
        hand.hand_file.clone(),
        objects.clone(),
        model.clone(),
        catalog.clone(),
    ));
    Ok((model, catalog))
}

/// The catalog index of the object env `index` of a vector of `count` gets ([`ObjectsConfig::selection_slot`]:
/// blocks of `objects.envs_per_object` envs when set, else contiguous balanced blocks over the selected objects).
/// Whether the vector covers every object is checked by `EnvConfig::check_vector_size`, not here (a single env
/// drawn for a picture is fine).
pub fn object_for_env(
    catalog: &ObjectCatalog,
    objects: &ObjectsConfig,
    index: usize,
    count: usize,
) -> CatchResult<usize> {
    let selected = catalog.selected();
    objects
        .selection_slot(index, count)
        .and_then(|slot| selected.get(slot))
        .copied()
        .ok_or_else(|| {
            CatchError::Input(format!(
                "env {index} of {count}: no object for it ({} selected, envs_per_object {})",
                selected.len(),
                objects.envs_per_object
            ))
        })
}

/// Builds env `index` of `count` for `cfg` in the run seeded with `run_seed`: shared hand model and catalog, object
/// by [`object_for_env`], the authors' fixed mass and inertia of the env from `run_seed`, `index` and `count`
/// ([`env_mass_inertia`], `objects.randomization.mass_distribution = "authors"`), initial seed `index` (reseed
/// with `Env::reset(Some(seed))`).
pub fn build_catch_env(
    cfg: &CatchConfig,
    hand: &HandConfig,
    objects: &ObjectsConfig,
    run_seed: u64,
    index: usize,
    count: usize,
) -> CatchResult<CatchEnv> {
    let (model, catalog) = shared_assets(hand, objects)?;
    let k = object_for_env(&catalog, objects, index, count)?;
    let object = &catalog.objects()[k];
    let fixed = env_mass_inertia(&objects.randomization, run_seed, index, count);
    CatchEnv::new(cfg, &model, hand, object, objects, fixed, index as u64)
}
