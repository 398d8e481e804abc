import sys
root='/work/wt/catch/ltc-envs/src/catch/'
def edit(path, pairs):
    s=open(root+path).read()
    for old,new in pairs:
        assert s.count(old)==1, (path, old)
        s=s.replace(old,new)
    open(root+path,'w').write(s)
edit('env.rs',[
("use super::config::{CatchConfig, SuccessMetric};","use super::config::{CatchConfig, SuccessMetric};\nuse super::disturb::Layout;"),
("use crate::objects::{CatalogObject, ObjectParams, ObjectsConfig, sample_randomization};",
 "use crate::objects::{\n    CatalogObject, ObjectParams, ObjectsConfig, ObservationDisturbance, sample_disturbance,\n    sample_randomization,\n};"),
("""    pub(super) goal_rot: Rotation,
""","""    pub(super) goal_rot: Rotation,
    /// This episode's hand poses, object start and goal (the task's, or disturbed).
    pub(super) layout: Layout,
    /// The observation errors of the current observation (`NONE` when the disturbance is off).
    pub(super) obs_noise: ObservationDisturbance,
"""),
("""            goal_rot: Rotation::IDENTITY,
            last_actions""","""            goal_rot: Rotation::IDENTITY,
            layout: Layout::of(&params),
            obs_noise: ObservationDisturbance::NONE,
            last_actions"""),
("""    /// The goal pose (fixed position of the task, orientation drawn at reset).
    pub fn goal(&self) -> Pose {
        Pose::from_parts(self.params.goal, self.goal_rot)
    }""","""    /// The goal pose (the task's position, moved with the catcher by the disturbance; orientation drawn at reset).
    pub fn goal(&self) -> Pose {
        Pose::from_parts(self.layout.goal, self.goal_rot)
    }

    /// This episode's start layout: hand poses, nominal object start and goal (the task's unless the disturbance
    /// is on).
    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// Whether `[env.objects.disturbance]` is on.
    pub(super) fn disturbed(&self) -> bool {
        self.object.objects.disturbance.enabled
    }

    /// Draws the observation errors of the next observation (nothing when the disturbance is off).
    fn draw_observation_noise(&mut self) {
        if self.disturbed() {
            self.obs_noise = sample_disturbance(&self.object.objects.disturbance, &mut self.rng);
        }
    }"""),
("""            goal: self.params.goal,
            roots""","""            goal: self.layout.goal,
            roots"""),
("""        let poses = [self.params.thrower.pose(), self.params.catcher.pose()];""","""        if self.disturbed() {
            let d = sample_disturbance(&self.object.objects.disturbance, &mut self.rng);
            self.layout = Layout::of(&self.params).disturbed(&d);
        }
        let poses = [self.layout.thrower.pose(), self.layout.catcher.pose()];"""),
("""        let start = self.params.object_start + Vector::from_array(r.position_offset);""","""        let start = self.layout.object_start + Vector::from_array(r.position_offset);"""),
("""        self.reset_episode()
            .and_then(|()| self.write_obs(obs, true))""","""        self.reset_episode()
            .and_then(|()| {
                self.draw_observation_noise();
                self.write_obs(obs, true)
            })"""),
("""        self.episode_return += f64::from(terms.total);
        self.write_obs(obs, false)?;""","""        self.episode_return += f64::from(terms.total);
        self.draw_observation_noise();
        self.write_obs(obs, false)?;"""),
("""            goal_pos: self.params.goal,
            goal_rot: self.goal_rot,""","""            goal_pos: self.layout.goal,
            goal_rot: self.goal_rot,"""),
])
edit('sense.rs',[
("""use super::env::CatchEnv;""","""use super::disturb::disturb_observation;
use super::env::CatchEnv;"""),
("""    let (pos, rot, linvel, angvel) = env.object_state()?;
    Ok(ObsState {""","""    let (pos, rot, linvel, angvel) = env.object_state()?;
    let mut s = ObsState {"""),
("""        goal_pos: env.params().goal.to_array(),
        goal_quat: env.goal_rot.to_array(),
        shape_feature: env.shape_feature(),
    })""","""        goal_pos: env.layout.goal.to_array(),
        goal_quat: env.goal_rot.to_array(),
        shape_feature: env.shape_feature(),
    };
    if env.disturbed() {
        disturb_observation(&mut s, &env.obs_noise);
    }
    Ok(s)"""),
])
edit('mod.rs',[
("mod config;\n","mod config;\nmod disturb;\n"),
("pub use error::{CatchError, CatchResult};","pub use disturb::{Layout, axes_rotation, disturb_observation};\npub use error::{CatchError, CatchResult};"),
])
