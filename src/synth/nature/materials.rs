//! Colours and materials of one nature world: a palette drawn per seed, the shared material
//! table, and photo textures from the assets where they fit.

use super::{Builder, NatureStyle, scale3};
use crate::rng::Rng;
use crate::synth::assets::SurfaceClass;
use crate::synth::material::{Material, Rgb};

/// Colours of one world.
pub(super) struct Palette {
    pub(super) ground: Rgb,
    pub(super) broadleaf: Vec<Rgb>,
    pub(super) conifer: Vec<Rgb>,
    pub(super) birch: Vec<Rgb>,
    pub(super) bush: Vec<Rgb>,
    pub(super) flowers: Vec<Rgb>,
    pub(super) clothes: Vec<Rgb>,
}

pub(super) fn jitter(rng: &mut Rng, c: Rgb, amount: f64) -> Rgb {
    let s = 1.0 + rng.range(-amount, amount);
    [c[0] * s * rng.range(0.92, 1.08), c[1] * s * rng.range(0.92, 1.08), c[2] * s * rng.range(0.92, 1.08)]
}

impl Palette {
    pub(super) fn random(rng: &mut Rng, style: NatureStyle, autumn: bool) -> Self {
        let many = |rng: &mut Rng, bases: &[Rgb], n: usize, amount: f64| -> Vec<Rgb> {
            (0..n)
                .map(|_| {
                    let c = *rng.pick(bases);
                    jitter(rng, c, amount)
                })
                .collect()
        };
        let ground = match style {
            // Leaf litter and moss.
            NatureStyle::Forest => {
                if rng.chance(0.5) {
                    [0.11, 0.085, 0.05]
                } else {
                    [0.08, 0.09, 0.04]
                }
            }
            _ if autumn => [0.12, 0.14, 0.05],
            // Mown lawn to dry summer meadow.
            _ => crate::synth::pattern::mix([0.07, 0.17, 0.035], [0.16, 0.18, 0.06], rng.range(0.0, 0.6)),
        };
        let summer: [Rgb; 4] = [[0.06, 0.16, 0.04], [0.09, 0.2, 0.05], [0.05, 0.12, 0.035], [0.11, 0.19, 0.04]];
        let fall: [Rgb; 5] =
            [[0.42, 0.22, 0.03], [0.5, 0.36, 0.05], [0.3, 0.1, 0.02], [0.12, 0.17, 0.04], [0.38, 0.3, 0.05]];
        Self {
            ground: jitter(rng, ground, 0.15),
            broadleaf: if autumn { many(rng, &fall, 8, 0.15) } else { many(rng, &summer, 8, 0.2) },
            conifer: many(rng, &[[0.025, 0.065, 0.035], [0.035, 0.08, 0.03], [0.03, 0.06, 0.045]], 5, 0.2),
            birch: if autumn {
                many(rng, &[[0.45, 0.38, 0.06], [0.3, 0.3, 0.05]], 4, 0.15)
            } else {
                many(rng, &[[0.13, 0.25, 0.05], [0.16, 0.26, 0.06]], 4, 0.15)
            },
            bush: many(rng, &[[0.05, 0.13, 0.035], [0.08, 0.16, 0.04], [0.04, 0.1, 0.04]], 6, 0.2),
            flowers: many(
                rng,
                &[
                    [0.65, 0.04, 0.05],
                    [0.75, 0.55, 0.04],
                    [0.35, 0.1, 0.5],
                    [0.78, 0.76, 0.72],
                    [0.75, 0.3, 0.4],
                    [0.8, 0.3, 0.03],
                    [0.15, 0.2, 0.6],
                ],
                10,
                0.1,
            ),
            clothes: (0..6).map(|_| [rng.range(0.02, 0.5), rng.range(0.02, 0.5), rng.range(0.02, 0.5)]).collect(),
        }
    }
}

/// Shared materials of one world (indices into the material table).
#[derive(Default)]
pub(super) struct Mats {
    pub(super) broadleaf: Vec<u16>,
    pub(super) conifer: Vec<u16>,
    pub(super) birch: Vec<u16>,
    pub(super) bush: Vec<u16>,
    pub(super) flowers: Vec<u16>,
    pub(super) fern: u16,
    pub(super) bark: u16,
    pub(super) conifer_bark: u16,
    pub(super) pine_upper: u16,
    pub(super) birch_bark: u16,
    pub(super) birch_foot: u16,
    pub(super) twig: u16,
    pub(super) rock: Vec<u16>,
    pub(super) gravel: u16,
    pub(super) earth: u16,
    pub(super) stone: u16,
    pub(super) wood: u16,
    pub(super) log: u16,
    pub(super) metal: u16,
    pub(super) lantern: u16,
    pub(super) water: u16,
    pub(super) soil: u16,
    pub(super) fence: u16,
    pub(super) hedge: u16,
    pub(super) shed: u16,
    pub(super) roof: u16,
    pub(super) door: u16,
    pub(super) glass: u16,
    pub(super) skin: u16,
    pub(super) model: Vec<u16>,
}

impl Builder<'_> {
    /// A photo material of `class` if the assets have one (chosen by `rng`), else `fallback`.
    pub(super) fn photo_or(&mut self, class: SurfaceClass, tint: Rgb, fallback: Material) -> Material {
        let photos = self.assets.photos_of(class);
        if photos.is_empty() {
            return fallback;
        }
        let p = *self.rng.pick(&photos);
        let salt = self.rng.next_u64();
        p.material(tint, 0.25, salt)
    }

    pub(super) fn make_materials(&mut self) {
        let p = &self.palette;
        let (broad, conifer, birch, bush, flowers) =
            (p.broadleaf.clone(), p.conifer.clone(), p.birch.clone(), p.bush.clone(), p.flowers.clone());
        let ground = p.ground;
        for (list, colours) in [(0, broad), (1, conifer), (2, birch), (3, bush), (4, flowers)] {
            for c in colours {
                let salt = self.rng.next_u64();
                let m = self.material(Material::Foliage { color: c, salt });
                match list {
                    0 => self.mats.broadleaf.push(m),
                    1 => self.mats.conifer.push(m),
                    2 => self.mats.birch.push(m),
                    3 => self.mats.bush.push(m),
                    _ => self.mats.flowers.push(m),
                }
            }
        }
        let salt = self.rng.next_u64();
        let ground_mat = match self.style {
            NatureStyle::Forest => Material::Plain { color: ground, noise: 0.45, salt },
            // The blotchy leaf pattern reads as uneven lawn at a walker's distance.
            _ => Material::Foliage { color: ground, salt },
        };
        let ground_mat = if self.style == NatureStyle::Forest {
            ground_mat
        } else {
            self.photo_or(SurfaceClass::Grass, [1.0; 3], ground_mat)
        };
        let g = self.material(ground_mat);
        self.terrain.material = g;
        let fern = jitter(&mut self.rng, [0.09, 0.2, 0.04], 0.15);
        let salt = self.rng.next_u64();
        self.mats.fern = self.material(Material::Foliage { color: fern, salt });
        let bark = jitter(&mut self.rng, [0.1, 0.075, 0.05], 0.2);
        let bark_m = self.photo_or(SurfaceClass::Bark, [1.0; 3], Material::Bark { color: bark });
        self.mats.bark = self.material(bark_m);
        self.mats.conifer_bark = self.material(Material::Bark { color: [0.09, 0.06, 0.045] });
        self.mats.pine_upper = self.material(Material::Bark { color: [0.3, 0.13, 0.05] });
        self.mats.birch_bark = self.material(Material::Bark { color: [0.62, 0.6, 0.55] });
        self.mats.birch_foot = self.material(Material::Bark { color: [0.12, 0.11, 0.1] });
        self.mats.twig = self.material(Material::Bark { color: [0.09, 0.08, 0.07] });
        for c in [[0.3, 0.29, 0.27], [0.22, 0.22, 0.2], [0.2, 0.22, 0.14]] {
            let c = jitter(&mut self.rng, c, 0.15);
            let salt = self.rng.next_u64();
            let m = self.material(Material::Plain { color: c, noise: 0.35, salt });
            self.mats.rock.push(m);
        }
        let gravel = jitter(&mut self.rng, [0.22, 0.2, 0.165], 0.12);
        let salt = self.rng.next_u64();
        let gravel_m =
            self.photo_or(SurfaceClass::Gravel, [1.0; 3], Material::Plain { color: gravel, noise: 0.4, salt });
        self.mats.gravel = self.material(gravel_m);
        let earth = jitter(&mut self.rng, [0.16, 0.11, 0.065], 0.12);
        let salt = self.rng.next_u64();
        self.mats.earth = self.material(Material::Plain { color: earth, noise: 0.35, salt });
        let stone = jitter(&mut self.rng, [0.3, 0.28, 0.25], 0.12);
        let salt = self.rng.next_u64();
        let stone_m = self.photo_or(SurfaceClass::Stone, [1.0; 3], Material::Plain { color: stone, noise: 0.3, salt });
        self.mats.stone = self.material(stone_m);
        let wood = jitter(&mut self.rng, [0.28, 0.16, 0.08], 0.2);
        let salt = self.rng.next_u64();
        self.mats.wood = self.material(Material::Plain { color: wood, noise: 0.2, salt });
        let salt = self.rng.next_u64();
        self.mats.log = self.material(Material::Plain { color: [0.11, 0.08, 0.05], noise: 0.4, salt });
        self.mats.metal = self.material(Material::Plain { color: [0.04, 0.05, 0.045], noise: 0.1, salt: 3 });
        self.mats.lantern = self.material(Material::Plain { color: [0.7, 0.68, 0.6], noise: 0.0, salt: 0 });
        self.mats.water = self.material(Material::Plain { color: [0.02, 0.045, 0.045], noise: 0.15, salt: 9 });
        self.mats.soil = self.material(Material::Plain { color: [0.08, 0.05, 0.03], noise: 0.3, salt: 10 });
        let fence = jitter(&mut self.rng, [0.45, 0.4, 0.33], 0.3);
        self.mats.fence = self.material(Material::Fence { color: fence });
        let hedge = jitter(&mut self.rng, [0.04, 0.11, 0.03], 0.15);
        let salt = self.rng.next_u64();
        let hedge_m = self.photo_or(SurfaceClass::Foliage, [1.0; 3], Material::Foliage { color: hedge, salt });
        self.mats.hedge = self.material(hedge_m);
        let shed = *self.rng.pick(&[[0.3, 0.18, 0.09], [0.12, 0.2, 0.12], [0.35, 0.36, 0.34], [0.15, 0.2, 0.28]]);
        let shed = jitter(&mut self.rng, shed, 0.15);
        let salt = self.rng.next_u64();
        self.mats.shed = self.material(Material::Plain { color: shed, noise: 0.15, salt });
        self.mats.roof = self.material(Material::Plain { color: [0.05, 0.05, 0.055], noise: 0.2, salt: 11 });
        self.mats.door = self.material(Material::Plain { color: scale3(shed, 0.6), noise: 0.1, salt: 12 });
        self.mats.glass = self.material(Material::Plain { color: [0.03, 0.04, 0.05], noise: 0.05, salt: 13 });
        self.mats.skin = self.material(Material::Plain { color: [0.45, 0.3, 0.22], noise: 0.1, salt: 5 });
        for _ in 0..3 {
            let t = jitter(&mut self.rng, [1.0, 1.0, 1.0], 0.1);
            let m = self.material(Material::Model { tint: t });
            self.mats.model.push(m);
        }
    }
}
