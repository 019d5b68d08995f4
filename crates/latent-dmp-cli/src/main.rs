fn main() {
    println!("latent-dmp: not implemented yet");
}
