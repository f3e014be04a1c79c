use cylstereo::camera::*;
use cylstereo::render::raycast::AnalyticScene;
use image::DynamicImage;
fn main() {
    let e = PanoCamera::Equirect(Equirect::new(512, 256).unwrap());
    for (name, s) in [("cyl", AnalyticScene::cylinder_room(2.5, 1.5, 1.0)), ("box", AnalyticScene::box_room(glam::DVec3::new(-2.0,-1.2,-3.0), glam::DVec3::new(3.5,1.6,2.5))), ("floor", AnalyticScene::floor_and_objects())] {
        let t = std::time::Instant::now();
        let (img, _) = s.render_panorama(&e);
        println!("{name} {:?}", t.elapsed());
        DynamicImage::ImageRgb32F(img).to_rgb8().save(format!("/tmp/rc_{name}.png")).unwrap();
        let ods = OdsCamera::with_default_merge(512, 256, 0.064).unwrap();
        let l = DynamicImage::ImageRgb32F(s.render_ods(&ods, Eye::Left)).to_rgb8();
        let r = DynamicImage::ImageRgb32F(s.render_ods(&ods, Eye::Right)).to_rgb8();
        cylstereo::render::anaglyph(&l, &r, cylstereo::render::AnaglyphMode::Dubois).unwrap().save(format!("/tmp/rc_{name}_ana.png")).unwrap();
    }
}
