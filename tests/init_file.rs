//! The test description that documents itself (issue #22, item 6): `slipsim init` writes every
//! section a user edits, each key commented, and the file parses back into exactly the embedded
//! default's model and test.

mod common;

use common::{slipsim, temp_dir};
use slipsim::control::TestSpec;
use slipsim::model::{DEFAULT_TOML, load_str};

/// The text `slipsim init` prints.
fn init_text() -> String {
    let o = slipsim(&["init"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8(o.stdout).unwrap()
}

/// The init file is the embedded default: the same model (every matrix, channel, shaker value:
/// `Model`'s `PartialEq`) and the same effective test (`TestSpec`'s `PartialEq`, every field to
/// the bit), and `slipsim spec` on it prints what it prints on the embedded default.
#[test]
fn init_file_is_the_default_model_and_test() {
    let text = init_text();
    let (model, loaded) = load_str(&text, "init.toml").unwrap();
    let (default, default_loaded) = load_str(DEFAULT_TOML, "default").unwrap();
    assert!(
        default_loaded.test.is_none(),
        "the embedded default has no [test]"
    );
    assert!(
        model == default,
        "the init file's model differs from the default's"
    );
    let doc = loaded.test.expect("the init file has a [test] section");
    let spec = TestSpec::from_doc(&doc, &model).unwrap();
    assert_eq!(spec, TestSpec::table_4_4(&default));
    // The CLI's view: `spec --json` on the written file and on the embedded default.
    let dir = temp_dir("init-spec");
    let path = dir.join("init.toml");
    let w = slipsim(&["init", "--out", path.to_str().unwrap()]);
    assert!(w.status.success(), "{}", String::from_utf8_lossy(&w.stderr));
    let a = slipsim(&["spec", "--json", path.to_str().unwrap()]);
    let b = slipsim(&["spec", "--json"]);
    assert!(a.status.success(), "{}", String::from_utf8_lossy(&a.stderr));
    assert_eq!(
        String::from_utf8_lossy(&a.stdout),
        String::from_utf8_lossy(&b.stdout)
    );
}

/// The keys the parser accepts in a section, from the parser itself: a file with an unknown key
/// there is refused with serde's "expected one of `a`, `b`, …" list.
fn accepted_keys(section: &str) -> Vec<String> {
    let probe = "no_such_key_zz = 1\n";
    let text = match section {
        // The default has these two: the unknown key goes inside them.
        "shaker" | "shaker.amplifier" => {
            let header = format!("[{section}]\n");
            assert!(DEFAULT_TOML.contains(&header));
            DEFAULT_TOML.replacen(&header, &format!("{header}{probe}"), 1)
        }
        "test_mass" => format!("{DEFAULT_TOML}\n[[test_mass]]\n{probe}"),
        _ => format!("{DEFAULT_TOML}\n[{section}]\n{probe}"),
    };
    let err = match load_str(&text, "probe.toml") {
        Ok(_) => panic!("[{section}]: an unknown key was accepted"),
        Err(e) => format!("{e:?}"),
    };
    let list = err
        .split("expected one of")
        .nth(1)
        .unwrap_or_else(|| panic!("[{section}]: no key list in {err}"));
    let keys: Vec<String> = list
        .split('`')
        .skip(1)
        .step_by(2)
        .map(str::to_string)
        .collect();
    assert!(keys.len() >= 4, "[{section}]: too few keys in {err}");
    keys
}

/// Every key the parser accepts in `[test]`, `[test.drive_filter]`, `[test.limits]`,
/// `[shaker]`, `[shaker.amplifier]` and `[[test_mass]]` appears in the init file as `key =`
/// (written or commented out) inside its section, with a comment line naming it.
#[test]
fn init_file_names_every_key() {
    let text = init_text();
    for (section, header) in [
        ("test", "[test]"),
        ("test.drive_filter", "[test.drive_filter]"),
        ("test.limits", "[test.limits]"),
        ("shaker", "[shaker]"),
        ("shaker.amplifier", "[shaker.amplifier]"),
        ("test_mass", "[[test_mass]]"),
    ] {
        let keys = accepted_keys(section);
        // The section's text: from its header to the next header.
        let start = text
            .find(&format!("\n{header}\n"))
            .or_else(|| text.find(&format!("\n# {header}\n")))
            .unwrap_or_else(|| panic!("no {header} in the init file"));
        let body = &text[start + header.len() + 2..];
        let end = body
            .lines()
            .scan(0usize, |pos, l| {
                let at = *pos;
                *pos += l.len() + 1;
                Some((at, l))
            })
            .find(|(_, l)| {
                let l = l.trim_start_matches("# ");
                l.starts_with('[') && !l.starts_with("[[\"") && l.ends_with(']') && !l.contains('=')
            })
            .map_or(body.len(), |(at, _)| at);
        let body = &body[..end];
        for k in &keys {
            // Tables of their own (`drive_filter`, `limits`, `amplifier`) are their sections.
            if matches!(k.as_str(), "drive_filter" | "limits" | "amplifier")
                && text.contains(&format!("[{section}.{k}]"))
            {
                continue;
            }
            let written = body.lines().any(|l| {
                let l = l.trim_start_matches('#').trim_start();
                l.starts_with(&format!("{k} ="))
            });
            assert!(
                written,
                "[{section}] key `{k}` is not in the init file's {header}:\n{body}"
            );
            let commented = body
                .lines()
                .any(|l| l.starts_with('#') && l.contains(k.as_str()));
            assert!(
                commented,
                "[{section}] key `{k}` has no comment in {header}"
            );
        }
    }
}
