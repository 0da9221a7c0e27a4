fn main() {
    let tube = coriolis::load_tube(std::path::Path::new("fixtures/sultan_hemp_utube.toml")).unwrap();
    let a = coriolis::analyze(&tube, &Default::default()).unwrap();
    println!("{} {} {:?}", a.omega, a.sensitivity, a.modes);
}
