//! Small OBJ files' import against tobj's parse alone, alternated in one process: each round
//! parses the file with tobj (the options Lantern's importer uses) and then imports it with
//! Lantern; the figure is the median of the rounds' ratios. Alternating keeps the ratio honest on
//! a machine whose speed drifts during a run, which criterion's one-after-the-other groups do not.
//!
//! `cargo run --release --example obj_import_alternated -- [--rounds N] FILE.obj ...`

use std::path::Path;
use std::time::Instant;

fn main() {
    let mut args = std::env::args().skip(1).peekable();
    let mut rounds = 400usize;
    let mut files = Vec::new();
    while let Some(arg) = args.next() {
        if arg == "--rounds" {
            rounds = args.next().and_then(|n| n.parse().ok()).expect("--rounds N");
        } else {
            files.push(arg);
        }
    }
    let options =
        tobj::LoadOptions { single_index: false, triangulate: false, ignore_points: true, ignore_lines: true };
    println!("| file | tobj parse | Lantern import | ratio |\n| --- | ---: | ---: | ---: |");
    for file in files {
        let path = Path::new(&file);
        let bytes = std::fs::read(path).expect("the file reads");
        let (mut parse_ms, mut import_ms) = (Vec::with_capacity(rounds), Vec::with_capacity(rounds));
        for _ in 0..rounds {
            let start = Instant::now();
            let parsed = tobj::load_obj_buf(&mut std::io::Cursor::new(&bytes), &options, |_| {
                Ok((Vec::new(), std::collections::HashMap::default()))
            });
            drop(std::hint::black_box(parsed.expect("tobj parses the file")));
            parse_ms.push(start.elapsed().as_secs_f64() * 1e3);
            let start = Instant::now();
            let model = lantern::import::load_model_bytes(path, &bytes, &lantern::import::ImportOptions::default());
            std::hint::black_box(model.expect("Lantern imports the file"));
            import_ms.push(start.elapsed().as_secs_f64() * 1e3);
        }
        let median = |mut v: Vec<f64>| {
            v.sort_by(f64::total_cmp);
            v[v.len() / 2]
        };
        // Each round's ratio compares two runs a few milliseconds apart, so the machine's drift
        // between rounds cancels; their median is the figure.
        let ratios: Vec<f64> = import_ms.iter().zip(&parse_ms).map(|(i, p)| i / p).collect();
        let (parse, import, ratio) = (median(parse_ms), median(import_ms), median(ratios));
        let name = path.file_name().map_or(file.clone(), |n| n.to_string_lossy().into_owned());
        println!("| {name} | {parse:.3} ms | {import:.3} ms | {ratio:.3} |");
    }
}
